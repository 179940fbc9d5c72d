// deepsig: manual segments from a tab-separated label table.
//
// Wang & Neff (MIG 2015), section 5.2.2, index a manually segmented database ("847 segments
// with clear semantic meanings"). Such segmentations come as tables, one segment per row:
//
//   file<TAB>start_frame<TAB>end_frame<TAB>label        header: column names, any order;
//   amc/02_01.amc<TAB>1<TAB>120<TAB>walk                 other columns are ignored
//   amc/02_01.amc<TAB>121<TAB>300<TAB>turn
//
// Rules:
//   * fields are separated by one tab each; blanks (spaces) around a field are trimmed; every
//     row has exactly as many fields as the header;
//   * LF, CRLF and lone CR line ends, a UTF-8 byte order mark, and blank lines (anywhere,
//     including at the end) are accepted;
//   * frames are 1-based and inclusive, as AMC files number them (start_frame 1 is the first
//     frame); SegmentRow holds them 0-based, first = start_frame - 1, last = end_frame - 1;
//   * a table without start and end columns lists whole clips (one row per file, as the
//     HDM05 cut files are);
//   * the file column names a clip relative to the table's folder (unless absolute), after
//     prefix and suffix from SegmentTableOptions are applied, so a table that names trials
//     (CMU mocap6: `trial` = 13_29) can be mapped to files (../../amc/13_29.amc).
//
// Frames past a clip's end cannot be checked here (the table does not know the clips); the
// caller checks each row with `check_range` once it has loaded the clip.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/motion/segment.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Which columns hold what, and how the file column becomes a path.
struct SegmentTableOptions {
  /// Column holding the clip (required). Its value becomes file_prefix + value + file_suffix.
  std::string file_column = "file";
  std::string file_prefix;
  std::string file_suffix;
  /// Optional label column; rows get an empty label when the table has no such column.
  std::string label_column = "label";
  /// 1-based inclusive frame columns. Both present: a segment per row; both absent: whole
  /// clips; only one of them: an error.
  std::string start_column = "start_frame";
  std::string end_column = "end_frame";
};

/// One row of a segment table.
struct SegmentRow {
  /// The clip: base_dir / (prefix + value + suffix), lexically normalized; as written if
  /// absolute.
  std::filesystem::path file;
  /// 0-based inclusive frames (start_frame - 1, end_frame - 1). Both 0 when whole_clip.
  std::uint32_t first = 0;
  std::uint32_t last = 0;
  std::string label;
  /// 1-based line of the row in the table (for messages).
  std::size_t line = 0;
  /// The row covers its whole clip (the table has no start/end columns).
  bool whole_clip = false;
  /// Where check_range reports a problem: the table's name and the column of the end frame
  /// (or of the file field for whole-clip rows).
  std::string table;
  std::size_t column = 1;
};

/// Parses a segment table. `file` is the table's name in error messages; `base_dir` is the
/// folder relative file names are resolved against.
/// Throws parse_error (`file:line:col: error: ...`) for: an empty table (no header), an empty
/// or duplicate column name, a missing file column (the message lists the header's columns),
/// only one of the start/end columns, a row with the wrong number of fields, an empty file
/// name, a frame that is not a decimal integer, is 0 or negative or larger than 2^32-1, or a
/// start frame after the end frame, a UTF-16 or UTF-32 table ("UTF-16 is not supported
/// (convert the file to UTF-8)", see text_start in io/text.hpp). O(size of text); allocates
/// the rows.
inline std::vector<SegmentRow> parse_segment_table(std::string_view text, const std::string& file,
                                                   const std::filesystem::path& base_dir,
                                                   const SegmentTableOptions& options = {});

/// Reads and parses a table file; relative clip paths are resolved against its folder.
/// Throws io_error if it cannot be read, parse_error as parse_segment_table (with the path
/// as the file name).
inline std::vector<SegmentRow> read_segment_table(const std::filesystem::path& path,
                                                  const SegmentTableOptions& options = {});

/// The row's frames in a clip of `frames` frames (a whole-clip row gives [0, frames-1]).
/// Throws parse_error at the row's line (in row.table) when the segment ends past the clip,
/// for example `t.tsv:3:20: error: end_frame 500 is past the end of '02_01.amc' (343 frames)`,
/// or the clip is empty.
inline FrameRange check_range(const SegmentRow& row, std::size_t frames);

DEEPSIG_END_NAMESPACE

#include "deepsig/io/detail/segment_table_impl.hpp"
