// deepsig: reading and writing Acclaim ASF skeleton files (the CMU and HDM05 format).
//
// An ASF file describes a skeleton in sections introduced by `:keyword` lines:
//
//   :version 1.10                    skipped
//   :name VICON                      -> Skeleton::name()
//   :units mass 1.0 length 0.45 angle deg
//                                    -> mass_unit(), length_unit(); `angle rad` means every
//                                       axis, orientation and rotation limit is in radians and
//                                       is converted to degrees; unknown keys are ignored
//   :documentation                   free text until the next `:keyword` line, skipped
//   :root order TX TY TZ RX RY RZ / axis XYZ / position x y z / orientation x y z
//   :bonedata begin id/name/direction/length/axis/dof/limits end ...
//   :hierarchy begin  parent child child ...  end
//
// Keywords are case-insensitive, `#` at the start of a line begins a comment, line ends may
// be LF, CRLF, CR or a mix, and unknown `:sections` are skipped. Bones may be defined in any
// order and the hierarchy may list parents in any order.
//
// Mapping onto the joint model (see motion/skeleton.hpp):
//   * joints[0] is the root: offset = `position`, axis_degrees = `orientation`, axis_order from
//     `axis`, DOFs from `order` in the file's order.
//   * every bone becomes a joint, in depth-first order of the hierarchy (children in the order
//     the hierarchy lists them). Its offset is the parent bone's direction * length (zero for
//     children of the root, which has no length); axis, dof, limits, direction and length are
//     kept as parsed (angles in degrees).
//   * every leaf bone is followed by an end-site joint "<bone>_end" with offset
//     direction * length and no DOFs, so forward kinematics reaches the bone tips.
//   * all joints use RotationConvention::first_applied_first (`dof rx ry rz` rotates about x
//     first).
//
// Limits may be written `(-160.0 20.0)` or `( -160 20 )`, several per line or one per line.
// An infinite limit may be written `inf` / `-inf` (the Acclaim spec's notation for "no limit");
// every other value must be a finite number.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Parses ASF text. `file` is used only in error messages.
/// Throws parse_error (`file:line:col: error: ...`) for malformed input: an empty file, no
/// :bonedata section, a `begin` without `end`, a missing bone `name`/`direction`/`length`, a
/// value that is not a finite number, an unknown DOF name or field, a limits count different
/// from the DOF count, an unknown or repeated bone, a bone with two parents, a bone not
/// attached to the root, a cycle in :hierarchy, a bone whose direction * length is not finite
/// (reported at its `length`), more than kMaxFileJoints bones (reported at the first `begin`
/// too many), a UTF-16 or UTF-32 file ("UTF-16 is not supported (convert the file to UTF-8)";
/// a UTF-8 byte order mark is skipped, see text_start in io/text.hpp).
/// O(size of text + bones); allocates the skeleton and small per-bone tables.
Skeleton parse_asf(std::string_view text, const std::string& file);

/// Reads and parses an ASF file. Throws io_error if it cannot be read, parse_error as
/// parse_asf (messages carry `path` as the file name).
Skeleton read_asf(const std::filesystem::path& path);

/// Writes `skeleton` as ASF text (`:version 1.10`, `:name`, `:units` with `angle deg`,
/// `:documentation`, `:root`, `:bonedata`, `:hierarchy`). Numbers are written in the shortest
/// form that reads back to the same double, so write_asf followed by parse_asf reproduces every
/// field exactly.
/// Precondition (else skeleton_error naming the joint): the skeleton is ASF-shaped, i.e. every
/// child of a bone has an offset equal to that bone's direction * length (within 1e-9
/// relative), children of the root have a zero offset, an end site is the only child of a
/// bone, and joint names are single tokens that the ASF syntax can carry (not empty, no
/// blanks or control bytes, not starting with `#` or `:`, not `begin`/`end`/`root`). The
/// root is always written under the name `root`, as ASF requires. End-site joints are not
/// written: a reader recreates them from the leaf bones.
std::string write_asf(const Skeleton& skeleton);

/// write_asf, then write_file_atomic. Throws skeleton_error as write_asf, io_error on failure
/// to write (the destination is then untouched).
void save_asf(const std::filesystem::path& path, const Skeleton& skeleton);

DEEPSIG_END_NAMESPACE

#include "deepsig/io/detail/asf_impl.hpp"
