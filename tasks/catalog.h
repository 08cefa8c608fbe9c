// The WISER task catalog: 24 categories x {train, test} scenes of 12 tasks.
//
// A Catalog is immutable data loaded and validated once (from our own
// tasks/catalog.json, or from an original WISER asset pack, see
// asset_pack.h); everything that runs tasks reads it. Value types, safe to
// share between threads after loading.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace wiser::tasks {

enum class Split { kTrain, kTest };

// "train" / "test"; ParseSplit throws std::invalid_argument naming the value.
const char* SplitName(Split split);
Split ParseSplit(const std::string& name);

inline constexpr int kNumCategories = 24;
inline constexpr int kTasksPerScene = 12;

// A task's identity, printed as split/category/index (e.g. test/animal/4).
struct TaskId {
  Split split = Split::kTrain;
  std::string category;
  int index = 0;  // 0..11; index = 3 * cube_slot + picture_slot

  std::string ToString() const;
  // Parses "split/category/index"; throws std::invalid_argument naming the
  // text and the valid form.
  static TaskId Parse(const std::string& text);
  int cube_slot() const { return index / 3; }
  int picture_slot() const { return index % 3; }
  bool operator==(const TaskId& o) const {
    return split == o.split && category == o.category && index == o.index;
  }
  bool operator<(const TaskId& o) const;
};

// The benchmark's eight cube colours, RGB in [0, 1]: train scenes use a
// permutation of the first four, test scenes the same permutation of the last
// four (permutation i, in Python itertools.permutations order, for category i).
struct PaletteColour {
  const char* name;
  float r, g, b;
};
inline constexpr std::array<PaletteColour, 8> kCubePalette = {{{"red", 1, 0, 0},
                                                               {"green", 0, 1, 0},
                                                               {"blue", 0, 0, 1},
                                                               {"yellow", 1, 1, 0},
                                                               {"purple", 0.706f, 0, 1},
                                                               {"orange", 1, 0.549f, 0},
                                                               {"cyan", 0, 1, 1},
                                                               {"grey", 0.157f, 0.157f, 0.157f}}};

struct CubeColor {
  std::string name;  // e.g. "red"
  Eigen::Vector3f rgb{0, 0, 0};
};

// How a picture is made: {"emoji": "1F992"}, {"text": "7"}, {"shape": ...},
// {"flag": ...} for generated pictures (see pictures.h), or {"file": PATH}
// for a picture given as an image file (asset packs).
using PictureSource = nlohmann::json;

struct Picture {
  std::string id;  // unique within the catalog, e.g. "giraffe"
  PictureSource source;
  std::string literal;    // e.g. "the image of a giraffe"
  std::string knowledge;  // e.g. "the animal with the longest neck"
};

struct Task {
  TaskId id;
  std::string cube_phrase;      // e.g. "the red cube", "the leftmost cube"
  std::string picture_phrase;   // one of the picture's two phrasings
  bool cube_by_colour = true;   // false: positional phrase
  bool picture_literal = true;  // false: world-knowledge phrase
  std::string instruction;      // "Pick up {cube} and place it onto {picture}."
};

struct Scene {
  std::string category;
  int category_index = 0;  // 0..23
  Split split = Split::kTrain;
  std::array<CubeColor, 4> cubes;   // slot order, image-left first
  std::array<Picture, 3> pictures;  // slot order, image-left first
  std::array<Task, kTasksPerScene> tasks;
};

struct Catalog {
  std::string source;         // file or folder it was loaded from
  std::string version;        // catalog version, recorded in every run
  std::vector<Scene> scenes;  // category-major: (cat 0 train, cat 0 test, cat 1 train, ...)

  std::vector<std::string> CategoryNames() const;
  // Throws std::out_of_range naming the category and listing valid ones.
  const Scene& Find(Split split, const std::string& category) const;
  const Task& Find(const TaskId& id) const;
};

// The instruction for a cube phrase and a picture phrase:
// "Pick up {cube} and place it onto {picture}." with "the " prefixed where
// a phrase does not start with it.
std::string MakeInstruction(const std::string& cube_phrase, const std::string& picture_phrase);

// Loads and validates our catalog (JSON). Every violation throws
// std::runtime_error naming the file, category, split, task and field, and
// what is valid. See tasks/README.md for the format.
Catalog LoadCatalog(const std::string& path);
Catalog ParseCatalog(const nlohmann::json& json, const std::string& source);

// The bundled catalog, tasks/catalog.json, or the file the environment
// variable WISER_CATALOG names (tests use it to show what does not depend on
// the catalog).
std::string BundledCatalogPath();

}  // namespace wiser::tasks
