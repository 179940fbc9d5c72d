// deepsig: the umbrella header. Includes every public header of the library, stage by stage.
#pragma once

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"

// math
#include "deepsig/math/cpu.hpp"
#include "deepsig/math/eigen.hpp"
#include "deepsig/math/gemm.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"
#include "deepsig/math/vec.hpp"

// motion
#include "deepsig/motion/cmu_layout.hpp"
#include "deepsig/motion/convert.hpp"
#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/frame_range.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/layout_spec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/segment.hpp"
#include "deepsig/motion/skeleton.hpp"

// io
#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/binary.hpp"
#include "deepsig/io/bvh.hpp"
#include "deepsig/io/faiss.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/layout_file.hpp"
#include "deepsig/io/mapped_file.hpp"
#include "deepsig/io/segment_table.hpp"
#include "deepsig/io/text.hpp"

// features
#include "deepsig/features/features.hpp"

// learn
#include "deepsig/learn/denoiser.hpp"
#include "deepsig/learn/encoder.hpp"
#include "deepsig/learn/finetune.hpp"
#include "deepsig/learn/model.hpp"
#include "deepsig/learn/model_io.hpp"
#include "deepsig/learn/rbm.hpp"
#include "deepsig/learn/stack.hpp"
#include "deepsig/learn/standardize.hpp"
#include "deepsig/learn/units.hpp"

// index
#include "deepsig/index/database.hpp"
#include "deepsig/index/knn.hpp"
#include "deepsig/index/match.hpp"
#include "deepsig/index/repair.hpp"
#include "deepsig/index/signature.hpp"

// align
#include "deepsig/align/dtw.hpp"
#include "deepsig/align/dtw_bounds.hpp"

// eval
#include "deepsig/eval/baselines.hpp"
#include "deepsig/eval/metrics.hpp"
#include "deepsig/eval/weights.hpp"

// viz
#include "deepsig/viz/html.hpp"
#include "deepsig/viz/stick.hpp"
#include "deepsig/viz/svg.hpp"
