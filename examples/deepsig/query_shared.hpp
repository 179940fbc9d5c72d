// What `deepsig query` and `deepsig match` share: the database-model check, the distance options
// from --channels/--weights, and turning a motion file into its segments' signatures.
#pragma once

#include "cli.hpp"

#include <deepsig/index/match.hpp>
#include <deepsig/viz/svg.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cli {

int cmd_match(const Args& a);
int cmd_reconstruct(const Args& a);
/// `deepsig eval reconstruction` (reconstruct.cpp); `data` are the held-out clips.
int eval_reconstruction(const Args& a, const std::vector<std::string>& data);

/// input_error unless `db` was indexed with `model` (fingerprint, layout and signature shape).
void check_database_model(const deepsig::MotionDatabase& db, const deepsig::Model& model, const std::string& db_path,
                          const std::string& model_path);

/// Database clip `id` read from the path the database holds (cached in `clips`), its AMC's ASF
/// found beside it or else `asf`; input_error, one line starting with `purpose` ("cannot draw
/// the results"), when it cannot be read or no longer has the frames the database indexed. The
/// segments' frame ranges need no check here: MotionDatabase::segment never returns one outside
/// its clip's recorded frames (a mapped database throws format_error for a damaged one).
/// Defined in query.cpp; query, match and reconstruct use it.
const deepsig::Clip& database_clip(const deepsig::MotionDatabase& db, std::uint32_t id, const std::optional<fs::path>& asf,
                                   std::map<std::uint32_t, deepsig::Clip>& clips, AsfCache& asfs,
                                   const std::string& purpose);

/// "16_15.amc frames 66-135": the file name of `path` and `r` 1-based, inclusive (captions).
std::string clip_frames(const std::string& path, deepsig::FrameRange r);

/// --channels NAME,... and --weights W,... as a channel mask and eq. 5 weights.
deepsig::QueryOptions parse_distance_options(const Args& a, const deepsig::Model& model);

/// A motion file cut into segments (--frames A:B when allowed, else --segments, default auto;
/// the whole clip when cutting finds none) and encoded: ranges.size() signatures of
/// model.words_per_signature() words each.
struct EncodedFile {
  Loaded loaded;
  std::vector<deepsig::FrameRange> ranges;
  std::vector<std::uint32_t> signatures;
};
EncodedFile encode_file(const Args& a, const std::string& file, const deepsig::Model& model, bool allow_frames);


}  // namespace cli
