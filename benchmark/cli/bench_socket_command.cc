// `wiser bench socket`: per-step round trip of the full observation against
// a policy server on loopback, and wiser's own share of it.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <regex>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/cli/task_flags.h"
#include "common/numeric.h"
#include "common/stopwatch.h"
#include "policies/socket_policy.h"
#include "scenes/render/renderer.h"
#include "tasks/scene_setup.h"

namespace wiser::benchmark {
namespace {

using Clock = std::chrono::steady_clock;

// The example policy server as a child process; its first line (stdout or
// stderr) naming ws://HOST:PORT gives the port. The pipe stays open until the
// server is stopped, so its later output cannot kill it with SIGPIPE.
class ServerProcess {
 public:
  explicit ServerProcess(const std::string& script) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("bench socket: pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("bench socket: fork failed");
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      dup2(fds[1], STDERR_FILENO);
      close(fds[0]);
      close(fds[1]);
      setenv("PYTHONUNBUFFERED", "1", 1);  // the port line must not wait in a pipe buffer
      execl("/usr/bin/python3", "python3", script.c_str(), "--port", "0",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    std::string text;
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    const std::regex port_re(R"(ws://[^\s:/]+:(\d+))");
    while (Clock::now() < deadline) {
      pollfd p{fds[0], POLLIN, 0};
      if (poll(&p, 1, 200) <= 0) continue;
      char buf[512];
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      text.append(buf, static_cast<size_t>(n));
      std::smatch m;
      if (std::regex_search(text, m, port_re)) {
        port_ = std::stoi(m[1]);
        break;
      }
    }
    out_ = fds[0];
    if (port_ <= 0) {
      Stop();
      throw std::runtime_error("bench socket: '" + script +
                               "' printed no ws://HOST:PORT line within 30 s; it printed: " + text);
    }
  }
  ~ServerProcess() { Stop(); }
  void Stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    close(out_);
    pid_ = -1;
  }
  int port() const { return port_; }

 private:
  pid_t pid_ = -1;
  int port_ = -1;
  int out_ = -1;  // read end of the child's stdout/stderr
};

using common::Percentile;

}  // namespace

int BenchSocket(const std::vector<std::string>& args) {
  std::string policy;
  int queries = 200;
  int repeats = 5;
  TaskFlags task_flags;
  FlagParser flags("bench socket",
                   "Per-step round trip with the full observation (main 448x224 and wrist\n"
                   "images, state, prompt) against a policy server on loopback: median and\n"
                   "p99 round trip, the server's own compute (from its policy_timing /\n"
                   "server_timing, when it sends them) and wiser's overhead per step\n"
                   "(encoding, msgpack, decoding). Without --policy it starts the example\n"
                   "server policies/python/examples/openpi_style_server.py.");
  flags.AddString("policy", &policy,
                  "ws://HOST:PORT of a running server (default: start the example)");
  flags.AddInt("queries", &queries, "queries per repeat", 10, 100000);
  flags.AddInt("repeats", &repeats, "repeats (medians across repeats are printed)", 1, 100);
  flags.AddString("picture-cache", &task_flags.picture_cache, "folder for generated pictures");
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  std::unique_ptr<ServerProcess> server;
  if (policy.empty()) {
    const std::string script =
        std::string(WISER_SOURCE_DIR) + "/policies/python/examples/openpi_style_server.py";
    server = std::make_unique<ServerProcess>(script);
    policy = "ws://127.0.0.1:" + std::to_string(server->port());
  }
  const tasks::Catalog catalog = task_flags.Load();
  const tasks::Scene& scene = catalog.scenes.front();
  tasks::WorldOptions world_options;
  world_options.picture_cache = task_flags.picture_cache;
  const auto world = tasks::BuildWorld(scene, world_options);
  scenes::Simulation sim(world);
  sim.Reset();
  scenes::Renderer renderer(world->visuals());

  policies::SocketOptions options;
  options.connect_timeout = std::chrono::seconds(30);
  policies::SocketPolicy socket(policy, options);
  const policies::PolicyInfo info = socket.Start();
  policies::EpisodeContext context;
  context.task = &scene.tasks[0];
  context.sim = &sim;
  context.world = world;
  socket.BeginEpisode(context);
  policies::Observation obs;
  obs.episode = &context;
  obs.main_rgb =
      renderer.Render(world->main_camera(), world->X_WMainCamera(), sim.VisualPoses(), {}).rgb;
  obs.wrist_rgb =
      renderer.Render(world->wrist_camera(), sim.WristCameraPose(), sim.VisualPoses(), {}).rgb;
  obs.joint_positions = sim.Robot().q;

  std::vector<double> rtt_median, rtt_p99, codec_median, server_median, overhead_median;
  for (int r = 0; r < repeats; ++r) {
    std::vector<double> rtt, codec, server_ms;
    for (int q = 0; q < queries; ++q) {
      obs.step = q % scenes::kEpisodeSteps;
      const common::Stopwatch t0;
      const policies::ActionChunk chunk = socket.Infer(obs);
      rtt.push_back(t0.milliseconds());
      codec.push_back(socket.last_codec_ms());
      for (const char* key : {"server_timing", "policy_timing"}) {
        if (chunk.timing.contains(key) && chunk.timing[key].contains("infer_ms") &&
            chunk.timing[key]["infer_ms"].is_number()) {
          server_ms.push_back(chunk.timing[key]["infer_ms"].get<double>());
          break;
        }
      }
    }
    rtt_median.push_back(Percentile(rtt, 0.5));
    rtt_p99.push_back(Percentile(rtt, 0.99));
    codec_median.push_back(Percentile(codec, 0.5));
    if (!server_ms.empty()) {
      server_median.push_back(Percentile(server_ms, 0.5));
      overhead_median.push_back(Percentile(rtt, 0.5) - Percentile(server_ms, 0.5));
    }
  }
  std::printf("wiser bench socket  (%s, %s, %d queries x %d repeats; main %dx%d, wrist %dx%d)\n",
              policy.c_str(), info.protocol.c_str(), queries, repeats, obs.main_rgb.width,
              obs.main_rgb.height, obs.wrist_rgb.width, obs.wrist_rgb.height);
  std::printf("  round trip per step     median %.3f ms   p99 %.3f ms\n",
              Percentile(rtt_median, 0.5), Percentile(rtt_p99, 0.5));
  std::printf(
      "  wiser codec per step    median %.3f ms   (observation encode + msgpack + reply decode)\n",
      Percentile(codec_median, 0.5));
  if (!server_median.empty()) {
    std::printf("  server compute          median %.3f ms   (its infer_ms timing)\n",
                Percentile(server_median, 0.5));
    std::printf(
        "  beyond server compute   median %.3f ms   (round trip - server compute: wiser, "
        "transport, server-side msgpack)\n",
        Percentile(overhead_median, 0.5));
  }
  return 0;
}

}  // namespace wiser::benchmark
