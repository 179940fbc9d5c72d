// The `deepsig` command: the library's front door for people who have mocap files.
//
//   deepsig train DATA... -o MODEL [--features angles|positions] [--segments SPEC] [--epochs N]
//                 [--finetune N] [--seed S] [--threads N]
//                 (defaults: positions, windows:120:30, 50 epochs, 10 of fine-tuning; the
//                 paper's recipe is --features angles --segments auto --finetune 0)
//   deepsig index --model MODEL DATA... -o DB [--segments SPEC]
//   deepsig query --db DB --model MODEL FILE [--frames A:B] [-k 7] [--channels a,b] [--weights w,...]
//                 [--radius R] [--segments auto|clip] [--json]
//   deepsig eval retrieval --model MODEL --labels LABELS [--json]
//   deepsig eval correlation --model MODEL DATA... [--count 2000] [--json]
//   deepsig info [--json] [--asf FILE] [--fps N] FILE...
//   deepsig convert [--asf FILE] [--fps N] IN OUT
//
// Every command that reads many files reports a file it cannot read on stderr, goes on with
// the rest, and exits with status 2 at the end. A bad argument or a file that does not fit
// (a model of another layout than the database, frames out of range) prints one line on stderr
// and exits with status 2. See README.md and docs/ for what each command computes.
#include "cli.hpp"

#include <cstdio>
#include <string>
#include <string_view>

namespace {

constexpr const char* kUsage =
    "usage: deepsig train DATA... -o MODEL [--features angles|positions] [--segments SPEC]\n"
    "                     [--epochs N] [--finetune N] [--seed S] [--threads N] [--asf FILE] [--fps N]\n"
    "       deepsig index --model MODEL DATA... -o DB [--segments SPEC] [--asf FILE] [--fps N]\n"
    "       deepsig query --db DB --model MODEL FILE [--frames A:B] [-k 7] [--channels NAME,...]\n"
    "                     [--weights W,...] [--radius R] [--segments auto|clip] [--json]\n"
    "       deepsig eval retrieval --model MODEL --labels LABELS.tsv [--fit DATA [--segments SPEC]] [--json]\n"
    "       deepsig eval correlation --model MODEL DATA... [--count 2000] [--seed S] [--json]\n"
    "       deepsig info [--json] [--asf FILE] [--fps N] FILE...\n"
    "       deepsig convert [--asf FILE] [--fps N] IN OUT\n"
    "\n"
    "DATA are .amc/.bvh files or folders (searched recursively); an AMC finds its ASF beside it\n"
    "or in a sibling asf/ folder (--asf overrides); AMC is read at 120 fps unless --fps says\n"
    "otherwise. SPEC cuts clips into segments: auto (velocity minima, the paper's section 4.1),\n"
    "clip (each file one segment), windows:LEN:HOP (frames), or a .tsv with the columns file,\n"
    "start_frame, end_frame (1-based, inclusive) and optionally label. Frames on the command\n"
    "line and in output are 1-based, as AMC files number them.\n"
    "info also describes model (.dsm) and database (.dsdb) files.\n";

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
      a = cli::parse_args(argc, argv, 2, {"asf", "fps"}, {"json"});
      a.command = "info";
      return cli::cmd_info(a);
    }
    if (command == "convert") {
      a = cli::parse_args(argc, argv, 2, {"asf", "fps"}, {});
      return cli::cmd_convert(a);
    }
    if (command == "train") {
      a = cli::parse_args(argc, argv, 2,
                          {"output", "features", "segments", "epochs", "finetune", "seed", "threads", "asf", "fps"}, {});
      return cli::cmd_train(a);
    }
    if (command == "index") {
      a = cli::parse_args(argc, argv, 2, {"model", "output", "segments", "asf", "fps"}, {});
      return cli::cmd_index(a);
    }
    if (command == "query") {
      a = cli::parse_args(argc, argv, 2,
                          {"db", "model", "frames", "k", "channels", "weights", "radius", "segments", "asf", "fps"},
                          {"json"});
      return cli::cmd_query(a);
    }
    if (command == "eval") {
      a = cli::parse_args(argc, argv, 2, {"model", "labels", "fit", "segments", "count", "seed", "threads", "asf", "fps"},
                          {"json"});
      return cli::cmd_eval(a);
    }
  } catch (const cli::usage_error& e) {
    cli::print_error(e);
    std::fputs(kUsage, stderr);
    return 1;
  } catch (const deepsig::error& e) {
    cli::print_error(e);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "deepsig: error: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr, "deepsig: error: unknown command '%s'\n%s", argv[1], kUsage);
  return 1;
}
