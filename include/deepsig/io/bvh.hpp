// deepsig: reading and writing BVH (Biovision Hierarchy) files.
//
// A BVH file holds one skeleton and one motion on it:
//
//   HIERARCHY
//   ROOT Hips
//   {
//     OFFSET 0 0 0
//     CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
//     JOINT LHipJoint
//     {
//       OFFSET 0 0 0
//       CHANNELS 3 Zrotation Yrotation Xrotation
//       End Site
//       {
//         OFFSET 0 0 1
//       }
//     }
//   }
//   MOTION
//   Frames: 2
//   Frame Time: 0.0083333
//   <one line of values per frame, in channel order, joints depth-first>
//
// How it maps onto the joint model of motion/skeleton.hpp (read that header's comment):
//   * ROOT and JOINT blocks become joints in file order (depth-first, parents first). A
//     joint's `offset` is its OFFSET; its DOFs are its CHANNELS in the order listed
//     (Xposition -> tx, ..., Zrotation -> rz) with `RotationConvention::matrix_order`, so
//     `Zrotation Yrotation Xrotation` is M = Rz * Ry * Rx; the ASF axis is identity.
//   * Position channels give the joint's position on their axes in place of the OFFSET's
//     (`Joint::absolute_translation`), as MotionBuilder, Blender and three.js read them: a rig
//     that carries position channels on every joint (MotionBuilder exports such as the
//     Bandai-Namco set) repeats each OFFSET in its channels, and adding the two would double
//     every bone. For the usual root with OFFSET 0 0 0 both readings agree. write_bvh writes
//     an ASF-style translation (added to the offset) as offset + value.
//   * An `End Site` block becomes an end-site joint named "<parent>_end" with no DOFs and
//     its OFFSET, so forward kinematics yields the tip positions.
//   * Skeleton::name() is the root joint's name, format() is SourceFormat::bvh and
//     length_unit() is 1 (BVH files carry no unit). Motion::frame_time() is `Frame Time`.
//
// What the reader tolerates, because real exporters write it: keywords in any case
// (`HIERARCHY`, `hierarchy`, ...), `Frames:` / `Frames :` / `FRAMES:` and `Frame Time:` /
// `Frame Time :` / `FrameTime:` spellings, LF, CRLF, CR and mixed line ends in one file (the
// CMU conversions 131_0x.bvh mix CRLF headers with LF motion lines), tabs, trailing blanks,
// a UTF-8 byte order mark, bytes that are not UTF-8 in joint names, joint names with inner
// blanks (the name is the rest of the line), a `{` on the same line as its JOINT, leaf joints
// without an End Site, and motion values wrapped across lines (values are counted across any
// whitespace).
//
// What the reader rejects, with a parse_error whose what() is `file:line:col: error: msg` and
// whose position points at the offending token: a channel count other than 3 or 6; unknown
// or repeated channel names; a missing `{`, `}`, OFFSET or CHANNELS; a second ROOT (files
// with several skeletons are not supported); a missing MOTION section; a frame count the
// remaining bytes cannot hold (checked before anything is allocated); a frame time that is
// not positive and finite, or that makes the frame rate (1 / frame time, infinite for
// `4e-320`) or the duration (frames x frame time, infinite for 3 frames of `1e308`) infinite;
// a UTF-16 or UTF-32 file ("UTF-16 is not supported (convert the file to UTF-8)", see
// text_start in io/text.hpp); motion values that are not numbers, NaN, infinite or out of
// range; fewer or more values than `Frames` x channels; joint names defined twice; more than
// kBvhMaxJoints joints.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Most joints (End Sites included) a BVH file may declare: kMaxFileJoints, the cap every
/// skeleton reader applies (see motion/skeleton.hpp).
inline constexpr std::size_t kBvhMaxJoints = kMaxFileJoints;

/// Parses a whole BVH file held in `text`; `file` is used only in error messages.
/// Throws parse_error (see the list above) for malformed input; never reads outside `text`.
/// Complexity O(text.size()); allocates the skeleton and frames x channels doubles (at most
/// four times text.size() bytes, since every value takes at least two bytes of text).
inline Clip parse_bvh(std::string_view text, const std::string& file);

/// Reads and parses the BVH file at `path`. Throws io_error when it cannot be read and
/// parse_error (naming `path`) when it is malformed.
inline Clip read_bvh(const std::filesystem::path& path);

/// Formats `skeleton` and `motion` as a BVH file: tab-indented `HIERARCHY`, `ROOT`,
/// `JOINT`, `End Site`, `OFFSET`, `CHANNELS` (each joint's DOFs in its order), then `MOTION`,
/// `Frames:`, `Frame Time:` and one line per frame. Numbers use std::to_chars' shortest
/// round-trip form, so parse_bvh(write_bvh(s, m)) reproduces every offset and value exactly.
/// Joints are written depth-first with children in index order (the order parse_bvh
/// produces); frame columns follow that order. A non-end-site joint without children is
/// written without an End Site block. Indentation stops growing at 32 levels.
///
/// Preconditions, checked in every build (skeleton_error naming the joint otherwise): the
/// skeleton has joints and its root is not an end site; every non-end-site joint has 3 or 6
/// DOFs, RotationConvention::matrix_order and zero axis_degrees (an ASF skeleton therefore
/// does not qualify); every joint name can be written on one line and read back as is (not
/// empty, no line ends, no leading or trailing blanks, not ending in " {"); motion.dofs()
/// equals skeleton.dof_count(). deepsig::error is thrown when the frame time is not positive
/// and finite or a value is not finite. Complexity O(joints + frames x DOFs).
inline std::string write_bvh(const Skeleton& skeleton, const Motion& motion);

/// Writes write_bvh(skeleton, motion) to `path` atomically (temporary file, flush, rename):
/// on any failure the destination is left as it was. Throws what write_bvh throws, and
/// io_error when the file cannot be written.
inline void save_bvh(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion);

DEEPSIG_END_NAMESPACE

#include "deepsig/io/detail/bvh_impl.hpp"
