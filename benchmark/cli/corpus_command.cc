// `wiser corpus`: the wiser-mini pretraining corpus (benchmark/corpus.h).
#include <iostream>

#include "benchmark/cli/cli_flags.h"
#include "benchmark/cli/commands.h"
#include "benchmark/corpus.h"

namespace wiser::benchmark {

int CorpusCommand(const std::vector<std::string>& args) {
  CorpusOptions o;
  FlagParser flags(
      "corpus",
      "Render the wiser-mini pretraining corpus: random WISER-like scenes drawn\n"
      "from the knowledge table (never from the task catalog), frames at half the\n"
      "main camera's size and one label per frame. Resumable; deterministic from --seed.");
  flags.AddString("knowledge", &o.knowledge, "knowledge table (mini/knowledge.py --out)");
  flags.AddString("out", &o.out_dir, "output folder (created if missing)");
  flags.AddString("picture-cache", &o.picture_cache,
                  "folder for generated pictures (empty: OUT/pictures)");
  flags.AddInt("scenes", &o.scenes, "scenes to render", 1, 10000000);
  flags.AddInt("frames", &o.frames, "frames per scene", 1, 1000);
  flags.AddInt("seed", &o.seed, "corpus seed", 0, 2147483647);
  if (!flags.Parse(args)) {
    std::cout << flags.Help();
    return 0;
  }
  if (o.knowledge.empty())
    throw UsageError("--knowledge: give the knowledge table (mini/knowledge.py)");
  CorpusSummary k;
  try {
    k = MakeCorpus(o);
  } catch (const CorpusInputError& e) {
    throw UsageError(e.what());
  }
  std::cout << "corpus: " << o.scenes << " scenes x " << o.frames << " frames in " << o.out_dir
            << " (" << k.pictures << " pictures, " << k.colours << " colours; "
            << k.skipped_pictures << " pictures skipped: sources the renderer does not draw)\n";
  return 0;
}

}  // namespace wiser::benchmark
