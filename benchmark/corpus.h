// The wiser-mini pretraining corpus (`wiser corpus`): rendered frames of
// WISER-like table-top scenes with random pictures, random cube colours,
// jittered layouts and random arm poses (reaching a cube, holding one in the
// air, holding one over or on a picture, idling), with a label record per
// frame (where the TCP and every object are in the image, what is held,
// what is under it). Captions are made from these labels and the knowledge
// table by mini/corpus.py.
//
// What it reads: the knowledge table (mini/knowledge.py's output, made from
// Debian packages) for the pictures and colours, the robot URDF and the
// picture fonts. It never reads the task catalog: nothing here links or opens
// it, and tests/mini checks that the corpus is byte-identical when the
// catalog changes.
//
// Output (resumable: a scene whose two files exist is skipped; each file is
// written atomically):
//   OUT/corpus.json              parameters, knowledge digest, frame size
//   OUT/scenes/NNNNNN.json       the scene (cubes, pictures) and one label per frame
//   OUT/scenes/NNNNNN.rgb        frames, main camera at half size (224 x 112),
//                                RGB rows top-down, frame after frame
//
// Errors in what the caller gave (the knowledge table, a folder holding
// another corpus) are CorpusInputError, whose messages name the flags of
// `wiser corpus`. Single-threaded.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace wiser::benchmark {

struct CorpusOptions {
  std::string knowledge;  // the knowledge table (mini/knowledge.py --out)
  std::string out_dir = "wiser-corpus";
  std::string picture_cache;  // empty: OUT/pictures
  int scenes = 3000;
  int frames = 8;  // per scene
  int seed = 0;
};

// An unusable knowledge table, or an output folder holding a corpus made
// with other parameters.
class CorpusInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct CorpusColour {
  std::string name;
  Eigen::Vector3f rgb;  // 0..1
};

struct CorpusKnowledge {
  std::vector<nlohmann::json> pictures;  // entries whose source our renderer draws
  std::vector<CorpusColour> colours;
  int skipped_pictures = 0;  // sources it cannot draw (other kinds, or refused)
};

// Reads the knowledge table at `path`, keeping the pictures the renderer
// draws (each refused one is named on stderr). Throws CorpusInputError if it
// cannot be read, is not JSON, lacks the 'pictures' and 'colours' arrays, or
// has fewer than 3 drawable pictures or 4 colours.
CorpusKnowledge LoadCorpusKnowledge(const std::string& path);

struct CorpusSummary {
  int pictures = 0;  // drawable pictures of the knowledge table
  int colours = 0;
  int skipped_pictures = 0;
};

// Writes OUT/corpus.json and every scene of the corpus that is not there yet
// (progress on stderr). Throws CorpusInputError (see above), and
// std::runtime_error for a picture font or a file that cannot be written.
CorpusSummary MakeCorpus(const CorpusOptions& options);

}  // namespace wiser::benchmark
