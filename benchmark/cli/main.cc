// Entry point of the `wiser` binary: dispatches subcommands and turns
// exceptions into exit codes (0 ran, 1 harness/config error, 2 usage error).
#include <malloc.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "common/revision.h"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>&);
};

const Command kCommands[] = {
    {"render", "render the reset scene from every camera into PNG files",
     wiser::benchmark::RenderCommand},
    {"grasp-check", "scripted pick, carry, hold and release of one cube (physics check)",
     wiser::benchmark::GraspCheckCommand},
    {"expert", "run the privileged expert on the selected tasks; Grasp / Reach / Success table",
     wiser::benchmark::ExpertCommand},
    {"demos", "write the demonstration dataset (HDF5 per category and split, resumable)",
     wiser::benchmark::DemosCommand},
    {"export", "write demonstrations as a training dataset (LeRobot, RLDS), resumable",
     wiser::benchmark::ExportCommand},
    {"eval", "evaluate a policy (built-in, or a WebSocket policy server) into a run folder",
     wiser::benchmark::EvalCommand},
    {"serve", "listen for a policy that dials in, and evaluate it into a run folder",
     wiser::benchmark::ServeCommand},
    {"replay", "re-simulate a run folder from its actions and verify its results",
     wiser::benchmark::ReplayCommand},
    {"merge", "join shard run folders into one run", wiser::benchmark::MergeCommand},
    {"sweep", "GT-MPC planning-parameter grid (replan, horizon, keyframes) into run folders",
     wiser::benchmark::SweepCommand},
    {"report", "Grasp / Reach / Success tables and breakdowns of run folders",
     wiser::benchmark::ReportCommand},
    {"leaderboard", "verify and rank the run folders in a folder; the HTML site with --out",
     wiser::benchmark::LeaderboardCommand},
    {"web", "write the static HTML site for run folders", wiser::benchmark::WebCommand},
    {"corpus", "render the wiser-mini pretraining corpus (never reads the task catalog)",
     wiser::benchmark::CorpusCommand},
    {"facts", "write the camera, layout and shape facts that Python reads (JSON)",
     wiser::benchmark::FactsCommand},
    {"bench", "speed benchmarks: `wiser bench sim|demos|socket|gwm|env`",
     wiser::benchmark::BenchCommand},
};

void PrintUsage(std::FILE* out) {
  std::fprintf(out,
               "usage: wiser <command> [flags]   (wiser <command> --help for its flags)\n\n"
               "commands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-12s %s\n", c.name, c.summary);
  std::fprintf(out, "  %-12s %s\n", "version", "print the version and git revision");
}

}  // namespace

int main(int argc, char** argv) {
  // Camera frames (100-300 KB each) are allocated and freed every step; with
  // glibc's default 128 KB mmap threshold each one is a fresh mmap and a
  // storm of page faults (a fifth of demo recording time). Keep them on the
  // heap instead.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    PrintUsage(args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "version" || args[0] == "--version") {
    std::printf("wiser %s (git %s)\n", WISER_VERSION, wiser::common::GitRevision());
    return 0;
  }
  for (const auto& command : kCommands) {
    if (args[0] != command.name) continue;
    try {
      return command.run(std::vector<std::string>(args.begin() + 1, args.end()));
    } catch (const wiser::benchmark::UsageError& e) {
      std::cerr << "wiser " << command.name << ": " << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "wiser " << command.name << ": error: " << e.what() << "\n";
      return 1;
    }
  }
  std::string valid;
  std::vector<std::string> names = {"version"};
  for (const auto& c : kCommands) {
    valid += std::string(valid.empty() ? "" : ", ") + c.name;
    names.push_back(c.name);
  }
  const std::string nearest = wiser::benchmark::NearestName(args[0], names);
  std::cerr << "wiser: unknown command '" << args[0] << "'"
            << (nearest.empty() ? "" : "; did you mean '" + nearest + "'?") << " valid: " << valid
            << ", version\n";
  return 2;
}
