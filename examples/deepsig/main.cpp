// The `deepsig` command: the library's front door for people who have mocap files.
//
//   deepsig train DATA... -o MODEL [--features angles|positions] [--segments SPEC] [--epochs N]
//                 [--finetune N] [--seed S] [--threads N]
//                 (defaults: positions, windows:120:30, 50 epochs, 10 of fine-tuning; the
//                 paper's recipe is --features angles --segments auto --finetune 0)
//   deepsig index --model MODEL DATA... -o DB [--segments SPEC]
//   deepsig query --db DB --model MODEL FILE [--frames A:B] [-k 7] [--channels a,b] [--weights w,...]
//                 [--radius R] [--segments auto|clip|windows:L:H] [--json]
//   deepsig match --db DB --model MODEL FILE [-k 5] [--channels a,b] [--weights w,...] [--whole [--band N]]
//                 [--exclude-self] [--segments SPEC] [--json]
//   deepsig reconstruct --db DB --model MODEL FILE --channel NAME -o OUT [--method denoiser|hamming]
//   deepsig eval reconstruction --model MODEL --db DB HELD_OUT... [--channel NAME|all]
//   deepsig eval retrieval --model MODEL --labels LABELS [--json]
//   deepsig eval correlation --model MODEL DATA... [--count 2000] [--json]
//   deepsig info [--json] [--asf FILE] [--fps N] FILE...
//   deepsig convert [--asf FILE] [--fps N] [--force] [--onto RIG.bvh] IN OUT
//   deepsig export [--faiss OUT.index] [--npy PREFIX] DB
//   deepsig import (--faiss IN.index | --npy PREFIX) -o DB [--like DB | --shape CxB] [--fps N]
//
// convert to .amc writes OUT.amc and its skeleton OUT.asf, both or neither; an existing
// OUT.asf that holds another skeleton (other AMC files in that folder may use it) is replaced
// only with --force. A clip without frames cannot become an AMC file (deepsig would not read it).
//
// Every command that reads many files reports a file it cannot read on stderr, goes on with
// the rest, and exits with status 2 at the end. A bad argument or a file that does not fit
// (a model of another layout than the database, frames out of range) prints one line on stderr
// and exits with status 2. See README.md and docs/ for what each command computes.
#include "cli.hpp"
#include "query_shared.hpp"

#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <string_view>

namespace {

constexpr const char* kUsage =
    "usage: deepsig train DATA... -o MODEL [--features angles|positions] [--segments SPEC]\n"
    "                     [--epochs N] [--finetune N] [--denoiser-epochs N] [--seed S] [--threads N]\n"
    "                     [--asf FILE] [--fps N] [--kernels baseline|avx2|avx512]\n"
    "       deepsig index --model MODEL DATA... -o DB [--segments SPEC] [--asf FILE] [--fps N]\n"
    "       deepsig query --db DB --model MODEL FILE [--frames A:B] [-k 7] [--channels NAME,...]\n"
    "                     [--weights W,...] [--radius R] [--segments auto|clip|windows:L:H] [--json] [--svg PATH]\n"
    "                     [--html PAGE.html] [--stick PATH.svg]\n"
    "       deepsig match --db DB --model MODEL FILE [-k 5] [--channels NAME,...] [--weights W,...]\n"
    "                     [--whole [--band N]] [--exclude-self] [--segments auto|clip|windows:L:H] [--json]\n"
    "                     [--html PAGE.html]\n"
    "       deepsig eval retrieval --model MODEL --labels LABELS.tsv [--fit DATA [--segments SPEC]] [--json]\n"
    "                     [--match-segments auto|windows:LEN:HOP] [--match-cost dtw|subsequence|mean-min]\n"
    "                     [--channels NAME,...] [--weights W,...] [--per-label] [--learn-weights]\n"
    "       deepsig eval correlation --model MODEL DATA... [--count 2000] [--seed S] [--json] [--svg PATH]\n"
    "       deepsig eval match --model MODEL --labels LABELS.tsv [--min-segments 2 | --query-segments L]\n"
    "                     [--json]\n"
    "       deepsig reconstruct --db DB --model MODEL FILE --channel NAME -o OUT.amc|OUT.bvh\n"
    "                     [--method denoiser|hamming] [--donors 3] [--shortlist 20] [--blend FRAMES] [--band N]\n"
    "                     [--segments SPEC] [--json] [--stick PATH.svg] [--html PAGE.html]\n"
    "       deepsig eval reconstruction --model MODEL --db DB HELD_OUT_DATA... [--channel NAME|all]\n"
    "                     [--donors 3] [--shortlist 20] [--limit N] [--json]\n"
    "       deepsig info [--json] [--asf FILE] [--fps N] FILE...\n"
    "       deepsig info --joints [--json] [--asf FILE] FILE...\n"
    "       deepsig layout FILE [-o RIG.layout] [--name NAME] [--cpp] [--path-channel] [--asf FILE]\n"
    "       deepsig convert [--asf FILE] [--fps N] [--force] [--onto RIG.bvh] IN OUT\n"
    "       deepsig export [--faiss OUT.index] [--npy PREFIX] DB.dsdb\n"
    "       deepsig import (--faiss IN.index | --npy PREFIX) -o OUT.dsdb [--like DB.dsdb | --shape CxB]\n"
    "                     [--fps N]\n"
    "\n"
    "DATA are .amc/.bvh files or folders (searched recursively); an AMC finds its ASF beside it\n"
    "or in a sibling asf/ folder (--asf overrides); AMC is read at 120 fps unless --fps says\n"
    "otherwise. SPEC cuts clips into segments: auto (velocity minima, the paper's section 4.1),\n"
    "clip (each file one segment), windows:LEN:HOP (LEN and HOP in frames, windows:120:30, or\n"
    "both in seconds with an s suffix, windows:1s:0.25s), or a .tsv with the columns file,\n"
    "start_frame, end_frame (1-based, inclusive) and optionally label. Frames on the command\n"
    "line and in output are 1-based, as AMC files number them.\n"
    "--layout RIG.layout (train, index, query, match, eval) reads the clips through a layout file\n"
    "for another rig (docs/layout.md); train records it in the model, the other commands check it\n"
    "against the model's channel sizes. `deepsig layout FILE` writes a starter layout, every guess\n"
    "marked, and `info --joints` lists a file's joints, DOFs and rotation orders.\n"
    "train --kernels SET trains with exactly that kernel set, as DEEPSIG_MAX_ISA=SET does: the\n"
    "sets round differently, so the same seed gives the same model only with the same set;\n"
    "`info MODEL` says which set a model was trained with.\n"
    "info also describes model (.dsm) and database (.dsdb) files. convert to .amc also writes\n"
    "OUT.asf (both files or neither); it replaces an OUT.asf holding another skeleton only with\n"
    "--force. convert --onto RIG.bvh puts the motion on that BVH rig (its joints, matched by\n"
    "name, and channels), for example back onto the rig an AMC was converted from.\n"
    "export writes a database's signatures as a FAISS IndexBinaryFlat file (--faiss) and/or as\n"
    "NumPy arrays PREFIX.codes.npy (uint8, one row of ceil(bits/8) bytes per segment) and\n"
    "PREFIX.ids.npy (int64 segment ids) (--npy). import reads such codes back: --like DB takes\n"
    "the clips, frames, channels and model from DB (same segment count and code size), without\n"
    "it the database has one synthetic clip of one frame per code (channels c0, c1, ...).\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  const std::string_view command = argv[1];
  if (command == "-h" || command == "--help" || command == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  try {
    cli::Args a;
    if (command == "info") {
      a = cli::parse_args(argc, argv, 2, {"asf", "fps"}, {"json", "joints", "verify"});
      a.command = "info";
      return a.flag("joints") ? cli::cmd_joints(a) : cli::cmd_info(a);
    }
    if (command == "layout") {
      a = cli::parse_args(argc, argv, 2, {"asf", "fps", "output", "name"}, {"cpp", "path-channel"});
      a.command = "layout";
      return cli::cmd_layout(a);
    }
    if (command == "convert") {
      a = cli::parse_args(argc, argv, 2, {"asf", "fps", "onto"}, {"force"});
      return cli::cmd_convert(a);
    }
    if (command == "train") {
      a = cli::parse_args(argc, argv, 2,
                          {"output", "features", "segments", "epochs", "finetune", "seed", "threads", "asf", "fps",
                           "denoiser-epochs", "layout", "kernels"},
                          {});
      return cli::cmd_train(a);
    }
    if (command == "index") {
      a = cli::parse_args(argc, argv, 2, {"model", "output", "segments", "asf", "fps", "layout"}, {});
      return cli::cmd_index(a);
    }
    if (command == "query") {
      a = cli::parse_args(argc, argv, 2,
                          {"db", "model", "frames", "k", "channels", "weights", "radius", "segments", "asf", "fps", "svg",
                           "html", "stick", "layout"},
                          {"json"});
      return cli::cmd_query(a);
    }
    if (command == "match") {
      a = cli::parse_args(argc, argv, 2,
                          {"db", "model", "k", "channels", "weights", "band", "segments", "asf", "fps", "html", "layout"},
                          {"json", "whole", "exclude-self"});
      a.command = "match";
      return cli::cmd_match(a);
    }
    if (command == "reconstruct") {
      a = cli::parse_args(argc, argv, 2,
                          {"db", "model", "channel", "output", "method", "blend", "band", "segments", "asf", "fps", "seed",
                           "donors", "shortlist", "stick", "html"},
                          {"json"});
      a.command = "reconstruct";
      return cli::cmd_reconstruct(a);
    }
    if (command == "export") {
      a = cli::parse_args(argc, argv, 2, {"faiss", "npy"}, {});
      return cli::cmd_export(a);
    }
    if (command == "import") {
      a = cli::parse_args(argc, argv, 2, {"faiss", "npy", "output", "like", "shape", "fps"}, {});
      return cli::cmd_import(a);
    }
    if (command == "eval") {
      a = cli::parse_args(argc, argv, 2,
                          {"model", "labels", "fit", "segments", "count", "seed", "threads", "asf", "fps", "min-segments", "svg",
                           "query-segments", "db", "channel", "blend", "band", "limit", "donors", "shortlist", "layout",
                           "match-segments", "match-cost", "channels", "weights"},
                          {"json", "per-label", "learn-weights"});
      return cli::cmd_eval(a);
    }
  } catch (const cli::usage_error& e) {
    cli::print_error(e);
    std::fputs(kUsage, stderr);
    return 1;
  } catch (const deepsig::error& e) {
    cli::print_error(e);
    return 2;
  } catch (const std::bad_alloc&) {
    // Input files are capped (read_file's limit), but a huge valid input can still exhaust
    // memory: one line, not an abort.
    std::fflush(stdout);
    std::fputs("deepsig: error: out of memory\n", stderr);
    return 2;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "deepsig: error: %s\n", e.what());
    return 2;
  } catch (...) {
    std::fflush(stdout);
    std::fputs("deepsig: error: unexpected failure\n", stderr);
    return 2;
  }
  std::fprintf(stderr, "deepsig: error: unknown command '%s'\n%s", argv[1], kUsage);
  return 1;
}
