// deepsig: the umbrella header. Includes every public header of the library.
#pragma once

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"
