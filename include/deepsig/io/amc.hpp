// deepsig: reading and writing Acclaim AMC motion files (the CMU and HDM05 format).
//
// An AMC file holds the values of a skeleton's DOFs, frame by frame, and makes sense only
// with the ASF it was recorded for (see io/asf.hpp and find_asf_for_amc):
//
//   #!OML:ASF H:\some\capture\path.ASF     header: `#` comments (any bytes, e.g. Latin-1),
//   :FULLY-SPECIFIED                        `:FULLY-SPECIFIED`, `:DEGREES` or `:RADIANS`;
//   :DEGREES                                other `:keywords` are ignored
//   1                                       a frame: its number alone on a line,
//   root 10.4194 16.7048 -30.1003 ...       then one line per bone with DOFs, `name v1 v2 ...`
//   lowerback 7.86573 1.57272 6.3571
//   ...
//
// The root line's values follow the ASF `order`, every other bone's its `dof` list. Bones may
// come in any order within a frame, but every bone with DOFs must appear exactly once per
// frame; bones without DOFs (the hip joints) normally never appear and are accepted when they
// appear with no values. Frame numbers must increase by one from the first (CMU starts at 1).
// `:RADIANS` files have their rotation values converted to degrees, so a Motion always holds
// degrees (translations stay in the skeleton's length unit).
//
// Speed: parse_amc reads real CMU files at roughly 300-480 MB/s on one core (GCC 12, -O2,
// no -march=native; about 7-14 times a std::istringstream reader, bench/bench_amc_reader.cpp). It predicts each line's bone from the previous
// frame's order (one compare instead of a hash look-up), parses numbers with std::from_chars,
// allocates nothing per line, and reserves the frame storage once from a size estimate that is
// bounded by the text size.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// AMC files store no frame rate; CMU and HDM05 captured at 120 Hz.
inline constexpr double kAmcDefaultFrameTime = 1.0 / 120.0;

/// Parses AMC text recorded for `skeleton` into a Motion of frames x skeleton.dof_count()
/// values (degrees and the skeleton's length unit) at `frame_time` seconds per frame. Joint 0
/// is matched by the name `root`, the other joints by their names. `file` is used only in
/// error messages.
/// Throws parse_error (`file:line:col: error: ...`) for: an empty file or one without frames,
/// a UTF-16 or UTF-32 file (a UTF-8 byte order mark is skipped), a value line before the
/// first frame number, a negative frame number, a frame number that is not the previous plus
/// one or is larger than 2^32-1, more frames than `frame_time` can time (a duration that is
/// not finite), an unknown bone, a bone listed twice in a frame, a bone
/// missing from a frame (reported at the next frame line or the end of the file), a line with
/// too few or too many values for its bone, a value that is not a finite number.
/// Throws deepsig::error (`file: error: ...`) when `frame_time` is not positive and finite or
/// its frame rate 1 / frame_time is not finite (4e-320), in every build.
/// O(size of text); allocates the Motion (reserved once) and small per-skeleton tables.
Motion parse_amc(std::string_view text, const std::string& file, const Skeleton& skeleton,
                 double frame_time = kAmcDefaultFrameTime);

/// Reads and parses an AMC file. Throws io_error if it cannot be read, parse_error as
/// parse_amc (messages carry `path` as the file name).
Motion read_amc(const std::filesystem::path& path, const Skeleton& skeleton,
                double frame_time = kAmcDefaultFrameTime);

/// Writes `motion` as AMC text: `#!OML:ASF <skeleton name>.asf`, `:FULLY-SPECIFIED`,
/// `:DEGREES`, then frames numbered from 1 with the bones in joint order (joint 0 as `root`;
/// joints without DOFs are not written). Values use the shortest form that reads back to the
/// same double, so parse_amc(write_amc(s, m), ..., s) reproduces `m` exactly.
/// Throws skeleton_error if motion.dofs() != skeleton.dof_count() or a joint name cannot be
/// written as an AMC token (see write_asf); error if the motion has no frames (parse_amc
/// rejects an AMC file without frames, so none is written) or a value is not finite.
std::string write_amc(const Skeleton& skeleton, const Motion& motion);

/// write_amc, then write_file_atomic. Throws skeleton_error as write_amc, io_error on failure
/// to write (the destination is then untouched).
void save_amc(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion);

/// The ASF an AMC file belongs to: in the AMC's folder or a sibling `asf/` folder
/// (../asf/ relative to the AMC's folder), the ASF whose stem is the longest `_`-separated
/// prefix of the AMC's stem (the whole stem included): 02_01.amc -> 02.asf,
/// HDM_bd_kick_001_120.amc -> HDM_bd.asf. A longer prefix wins over a nearer folder; for equal
/// prefixes the AMC's own folder wins. Both `.asf` and `.ASF` are accepted.
/// Returns nullopt if none exists. Never throws for missing files (filesystem errors count as
/// "not found").
std::optional<std::filesystem::path> find_asf_for_amc(const std::filesystem::path& amc);

DEEPSIG_END_NAMESPACE

#include "deepsig/io/detail/amc_impl.hpp"
