// The `deepsig` command: what its subcommands share (argument parsing, loading clips, cutting
// them into segments, progress reports, JSON output). See main.cpp for the commands.
#pragma once

#include <deepsig/deepsig.hpp>

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cli {

namespace fs = std::filesystem;

/// A malformed command line (unknown option, missing or malformed value): printed as
/// "deepsig: error: ..." with the usage text, exit status 1.
struct usage_error : deepsig::error {
  using deepsig::error::error;
};

/// Well-formed arguments that do not fit the data (an unknown channel name, frames outside the
/// clip, a model of another layout than the database): one line "deepsig: error: ...", exit 2.
struct input_error : deepsig::error {
  using deepsig::error::error;
};

/// Parsed arguments: options by name (repeatable) and positional arguments.
struct Args {
  std::string command;
  std::map<std::string, std::vector<std::string>> options;
  std::vector<std::string> positional;

  [[nodiscard]] bool flag(const std::string& name) const { return options.count(name) != 0; }
  [[nodiscard]] std::optional<std::string> value(const std::string& name) const;
  [[nodiscard]] std::string value_or(const std::string& name, const std::string& fallback) const;
  [[nodiscard]] double number(const std::string& name, double fallback, double lo, double hi) const;
  [[nodiscard]] std::size_t count(const std::string& name, std::size_t fallback, std::size_t lo, std::size_t hi) const;
  [[nodiscard]] std::vector<std::string> values(const std::string& name) const;
};

/// Parses argv[first..]: `--name value` for options in `with_value`, `--name` for the others in
/// `flags`, `-k N` as `--k`. Throws usage_error for an unknown option or a missing value.
Args parse_args(int argc, char** argv, int first, const std::vector<std::string>& with_value,
                const std::vector<std::string>& flags);

/// `s` as a JSON string literal. Valid UTF-8 (RFC 3629: no overlong forms, surrogates or code
/// points above U+10FFFF) is copied as is, so `café.bvh` comes out as "café.bvh"; `"` and `\`
/// are escaped, control characters and DEL become \n, \t, \r or \u00XX, and every byte that
/// is not part of a valid UTF-8 sequence (a Latin-1 file name, say) becomes \ufffd. U+FFFD and
/// not \u00XX: \u00e9 would turn the byte E9 into the character é, a name the file does not
/// have, while U+FFFD is what UTF-8 decoders put where bytes cannot be decoded; either way the
/// output is valid Unicode, which strict JSON readers (RFC 8259, I-JSON) require.
std::string json_string(std::string_view s);
/// Length of the valid UTF-8 sequence starting at s[i] (1 for ASCII), or 0 when s[i] does not
/// start one.
std::size_t utf8_sequence_length(std::string_view s, std::size_t i);
/// `v` for JSON: printf's %.*g with `precision` digits, or `null` when v is NaN or infinite
/// (JSON has no such numbers; printf would print `inf`).
std::string json_number(double v, int precision = 6);
/// `v` as 8 lower-case hex digits (model fingerprints, signature words).
std::string hex32(std::uint32_t v);
std::string lower_extension(const fs::path& p);

struct Loaded {
  std::string format;  // "amc", "bvh" or "asf"
  deepsig::Clip clip;
  fs::path asf;  // the ASF used, for AMC
};
using AsfCache = std::map<fs::path, deepsig::Skeleton>;

/// Loads an AMC (with its ASF, found beside it unless `asf` is given), a BVH, or an ASF alone.
Loaded load_clip(const fs::path& path, const std::optional<fs::path>& asf, double fps, AsfCache& cache);

/// The motion files (.amc, .bvh) named by `inputs`: files as given, folders searched
/// recursively, in sorted order. Throws usage_error for a path that does not exist.
std::vector<fs::path> collect_motion_files(const std::vector<std::string>& inputs);

/// How clips are cut: "auto" (velocity-based, paper section 4.1), "clip" (each file one
/// segment), "windows:LEN:HOP", or a TSV of frame ranges. LEN and HOP are whole frame counts
/// (windows:120:30), or both seconds with an "s" suffix (windows:1s:0.25s, fractions allowed),
/// the same times at any frame rate: each clip resolves them with its own fps (window_frames).
/// "windows:LEN" means windows:LEN:LEN.
struct SegmentSpec {
  enum class Kind { automatic, clip, windows, table } kind = Kind::automatic;
  /// Windows: LEN and HOP, in frames (whole numbers) or, when `seconds`, in seconds.
  double length = 0.0, hop = 0.0;
  bool seconds = false;
  /// The spec as given (describe() prints it for windows in seconds).
  std::string text = "auto";
  fs::path table;
  /// "auto", "clip", the table's path, "windows:LEN:HOP" in frames as numbers (windows:120:30),
  /// or a seconds spec as given (windows:1s:0.25s).
  std::string describe() const;

  struct Frames {
    std::size_t length = 0, hop = 0;
  };
  /// A windows spec's LEN and HOP in frames of a clip at `fps`: as given for frames; for
  /// seconds length = max(2, round(LEN x fps)) and hop = max(1, round(HOP x fps)), at most
  /// 2^32-1.
  Frames window_frames(double fps) const;
};
/// Parses a SPEC given to option `flag` (named in the messages). Throws usage_error for
/// anything else: a LEN or HOP that is not positive, a fractional frame count, one of them in
/// seconds and the other in frames, more than 10^6 frames or seconds.
SegmentSpec parse_segment_spec(const std::string& s, const std::string& flag = "--segments");

/// One file's segments for `spec` (a table's rows for this file, or computed). Windows are
/// deepsig::fixed_windows (no tail window; a clip shorter than a window gives none).
std::vector<deepsig::FrameRange> cut(const deepsig::Motion& m, const deepsig::BoundLayout& bound, const SegmentSpec& spec);

/// Progress on stderr: a rewritten line on a terminal, plain lines otherwise.
class Progress {
 public:
  Progress();
  [[nodiscard]] bool terminal() const noexcept { return tty_; }
  /// A status line; on a terminal it replaces the previous one, otherwise printed when
  /// `plain` is true.
  void update(const std::string& line, bool plain);
  /// Ends the status line (on a terminal) and prints `line` as a permanent one.
  void done(const std::string& line);

 private:
  bool tty_ = false;
  std::size_t last_width_ = 0;
};

std::string format_seconds(double s);

/// Prints "deepsig: error: ..." style messages of deepsig errors.
void print_error(const std::exception& e);

/// Collects a training/indexing corpus: every file's segments and features, files that fail
/// are reported and skipped.
struct Corpus {
  struct ClipEntry {
    fs::path path;
    double fps = 0.0;
    std::uint32_t frames = 0;
    std::vector<deepsig::FrameRange> segments;
    std::vector<std::string> labels;  // per segment, from a table ("" otherwise)
  };
  std::vector<ClipEntry> clips;
  deepsig::FeatureSet features;
  std::size_t failed = 0;
};

/// The layout that input motion files are read through: `--layout FILE` when given, else the
/// model's own. A layout file given to a command that uses a trained model must have the
/// model's channel count and each channel's input size (DOFs for angles features, joints for
/// positions), so another rig's clips can be encoded by that model (cross-rig retrieval); the
/// model and database are not changed. Throws input_error (with both sizes) when it does not fit.
deepsig::LayoutSpec input_layout(const Args& a, const deepsig::Model& model);

/// Reads every input (files and folders, or the files a TSV names), cuts it per `spec`,
/// computes `features` for `layout` and appends them. Reports progress; prints and counts
/// files that cannot be read or do not fit the layout.
Corpus build_corpus(const std::vector<std::string>& inputs, const SegmentSpec& spec, const deepsig::LayoutSpec& layout,
                    const deepsig::FeatureSpec& features, const std::optional<fs::path>& asf, double fps,
                    Progress& progress);

int cmd_train(const Args& a);
int cmd_index(const Args& a);
int cmd_query(const Args& a);
int cmd_eval(const Args& a);
int cmd_joints(const Args& a);
int cmd_layout(const Args& a);
int cmd_info(const Args& a);
int cmd_convert(const Args& a);
/// `deepsig export` and `deepsig import` (export_cmd.cpp): FAISS IndexBinaryFlat and NumPy files.
int cmd_export(const Args& a);
int cmd_import(const Args& a);

}  // namespace cli
