// `deepsig export` and `deepsig import`: a database's signatures as a FAISS IndexBinaryFlat file
// or NumPy arrays (include/deepsig/io/faiss.hpp), and such codes back into a database.
//
//   deepsig export [--faiss OUT.index] [--npy PREFIX] DB.dsdb        (at least one of the two)
//   deepsig import (--faiss IN.index | --npy PREFIX) -o OUT.dsdb [--like DB.dsdb | --shape CxB] [--fps N]
//
// Neither format carries clips, frame ranges, channel names or the model. With --like, import
// takes all of them from DB.dsdb and replaces its signatures by the file's codes: the code count
// must be DB's segment count and the code size DB's (ceil(channels x bits / 8)); code r becomes
// segment r. Without --like it makes a database of one synthetic clip (the input's path, one
// frame per code at --fps, default 120; segment r is frame r) with --shape CxB channels x bits
// (default: the fewest channels of at most 64 bits that make 8 x code_size bits) named c0, c1,
// ...; its model descriptor is empty, so query/match refuse it, but info and the library read it.
#include "cli.hpp"

#include <deepsig/io/faiss.hpp>

#include <cstdio>
#include <optional>
#include <string>
#include <utility>

namespace cli {

namespace {

std::string shape_of(const deepsig::MotionDatabase& db) {
  return std::to_string(db.channels()) + " x " + std::to_string(db.bits_per_channel()) + " bits";
}

// "--shape CxB" as (C, B), usage_error when malformed.
std::pair<std::size_t, std::size_t> parse_shape(const std::string& s) {
  const std::size_t x = s.find('x');
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 2 || part.find_first_not_of("0123456789") != std::string::npos) return std::size_t{0};
    return static_cast<std::size_t>(std::stoul(part));
  };
  const std::size_t c = x == std::string::npos ? 0 : number(s.substr(0, x));
  const std::size_t b = x == std::string::npos ? 0 : number(s.substr(x + 1));
  if (c < 1 || c > 64 || b < 1 || b > 64) {
    throw usage_error("--shape needs CxB, channels and bits per channel in 1..64 (for example 5x32), got '" + s + "'");
  }
  return {c, b};
}

}  // namespace

int cmd_export(const Args& a_in) {
  Args a = a_in;
  a.command = "export";
  const auto faiss = a.value("faiss");
  const auto npy = a.value("npy");
  if (!faiss && !npy) throw usage_error("export needs --faiss OUT.index or --npy PREFIX (or both)");
  if (a.positional.size() != 1) throw usage_error("export needs exactly one DB.dsdb");
  const fs::path db_path = a.positional.front();
  // Mapped (a format-1 file is loaded): the export streams the signatures out of the mapping.
  // The checksum is not verified; `deepsig info --verify DB` does that.
  const deepsig::MotionDatabase db = deepsig::map_database(db_path);
  const std::size_t code_size = deepsig::code_size_of(db);
  const std::size_t bits = db.channels() * db.bits_per_channel();
  std::string what = std::to_string(db.size()) + " codes of " + std::to_string(code_size) + " bytes (" + shape_of(db);
  if (bits % 8 != 0) what += ", " + std::to_string(8 * code_size - bits) + " zero bits of padding";
  what += ")";
  Progress progress;
  if (faiss) {
    deepsig::save_faiss_binary_flat(db, *faiss);
    progress.done("wrote " + *faiss + ": FAISS IndexBinaryFlat, d = " + std::to_string(8 * code_size) + ", " + what);
  }
  if (npy) {
    deepsig::save_npy_export(db, *npy);
    const deepsig::NpyExportPaths p = deepsig::npy_export_paths(*npy);
    progress.done("wrote " + p.codes.string() + " (uint8, shape (" + std::to_string(db.size()) + ", " +
                  std::to_string(code_size) + ")) and " + p.ids.string() + " (int64 segment ids): " + what);
  }
  return 0;
}

int cmd_import(const Args& a_in) {
  Args a = a_in;
  a.command = "import";
  const auto faiss = a.value("faiss");
  const auto npy = a.value("npy");
  if (faiss.has_value() == npy.has_value()) throw usage_error("import needs one of --faiss IN.index or --npy PREFIX");
  const auto output = a.value("output");
  if (!output) throw usage_error("import needs -o OUT.dsdb");
  if (!a.positional.empty()) throw usage_error("import takes no positional arguments, got '" + a.positional.front() + "'");
  const auto like = a.value("like");
  if (like && (a.flag("shape") || a.flag("fps"))) {
    throw usage_error("import: --like takes the shape and clips from DB; --shape and --fps go without it");
  }
  std::optional<std::pair<std::size_t, std::size_t>> shape;
  if (const auto s = a.value("shape")) shape = parse_shape(*s);
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);

  const std::string source = faiss ? *faiss : deepsig::npy_export_paths(*npy).codes.string();
  const deepsig::BinaryCodes codes = faiss ? deepsig::load_faiss_binary_flat(*faiss) : deepsig::load_npy_export(*npy);
  deepsig::MotionDatabase db = [&] {
    if (like) return deepsig::database_with_codes(deepsig::map_database(*like), codes, source);
    const auto [c, b] = shape ? *shape : deepsig::default_shape(codes.code_size, source);
    return deepsig::database_from_codes(codes, c, b, faiss ? *faiss : *npy, fps, source);
  }();
  deepsig::save_database(db, *output);
  Progress progress;
  progress.done("wrote " + *output + ": " + std::to_string(db.size()) + " segments in " + std::to_string(db.clip_count()) +
                (db.clip_count() == 1 ? " clip" : " clips") + ", " + std::to_string(db.channels()) + " x " +
                std::to_string(db.bits_per_channel()) + "-bit signatures from " + source +
                (like ? ", clips, frames and model from " + *like : std::string(", one synthetic clip")));
  return 0;
}

}  // namespace cli
