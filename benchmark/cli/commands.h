// The `wiser` subcommands, one file each (benchmark/cli/<name>_command.cc).
// Each takes the arguments after its own name, writes tables to stdout and
// progress to stderr, and returns the process exit code (0 ran, 1 harness
// error or failed check); usage errors throw UsageError.
#pragma once

#include <string>
#include <vector>

namespace wiser::benchmark {

int RenderCommand(const std::vector<std::string>& args);
int GraspCheckCommand(const std::vector<std::string>& args);
int BenchCommand(const std::vector<std::string>& args);  // dispatches `wiser bench NAME`
int BenchSim(const std::vector<std::string>& args);      // `wiser bench sim`
int ExpertCommand(const std::vector<std::string>& args);
int DemosCommand(const std::vector<std::string>& args);
int BenchDemos(const std::vector<std::string>& args);  // `wiser bench demos`
int EvalCommand(const std::vector<std::string>& args);
int ServeCommand(const std::vector<std::string>& args);
int ReplayCommand(const std::vector<std::string>& args);
int MergeCommand(const std::vector<std::string>& args);
int BenchSocket(const std::vector<std::string>& args);  // `wiser bench socket`
int BenchEnv(const std::vector<std::string>& args);     // `wiser bench env`
int SweepCommand(const std::vector<std::string>& args);
int BenchGwm(const std::vector<std::string>& args);  // `wiser bench gwm`
int ReportCommand(const std::vector<std::string>& args);
int LeaderboardCommand(const std::vector<std::string>& args);
int WebCommand(const std::vector<std::string>& args);
int CorpusCommand(const std::vector<std::string>& args);  // wiser-mini pretraining corpus
int FactsCommand(const std::vector<std::string>& args);   // scene facts for Python
int ExportCommand(const std::vector<std::string>& args);  // demos as LeRobot / RLDS datasets

}  // namespace wiser::benchmark
