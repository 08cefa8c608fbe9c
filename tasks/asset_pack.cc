#include "tasks/asset_pack.h"
#include "common/file_io.h"
#include "common/text.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace wiser::tasks {
namespace {

namespace fs = std::filesystem;

constexpr const auto& kPalette = kCubePalette;  // the original's cube colours

constexpr const char* kValidColours =
    "4 distinct colours, each one of red, green, blue, yellow, purple, orange, cyan, grey "
    "or an RGB triple [r, g, b] with components in [0, 1]";
constexpr const char* kValidExpressions =
    "12 [cube phrase, picture phrase] pairs of non-empty strings, task = 3 * cube_slot + "
    "picture_slot";
constexpr const char* kLayout =
    "a folder holding configs/config_{i}.yaml (i in 0..23) and images/{i}_{name}/";

// 64-bit FNV-1a. Fields are separated by a zero byte so that concatenations
// cannot collide ("ab" + "c" vs "a" + "bc").
class Fnv1a64 {
 public:
  void Add(const std::string& bytes) {
    for (unsigned char c : bytes) Byte(c);
    Byte(0);
  }
  std::string Hex() const { return common::Hex64(hash_); }

 private:
  void Byte(unsigned char c) {
    hash_ ^= c;
    hash_ *= 0x100000001b3ULL;
  }
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

std::string Trim(const std::string& s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  const auto begin = std::find_if(s.begin(), s.end(), not_space);
  const auto end = std::find_if(s.rbegin(), s.rend(), not_space).base();
  return begin < end ? std::string(begin, end) : std::string();
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Whether `word` occurs in `text` with no letter or digit on either side.
bool ContainsWord(const std::string& text, const std::string& word) {
  if (word.empty()) return false;
  const auto is_word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0; };
  for (std::size_t at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) {
    const bool left_ok = at == 0 || !is_word(text[at - 1]);
    const std::size_t after = at + word.size();
    const bool right_ok = after == text.size() || !is_word(text[after]);
    if (left_ok && right_ok) return true;
  }
  return false;
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

// common::ReadFile, with the pack's own message: "asset pack: cannot read
// <what> <path>".
std::string ReadPackFile(const fs::path& path, const std::string& what) {
  try {
    return common::ReadFile(path.string());
  } catch (const std::runtime_error&) {
    throw std::runtime_error("asset pack: cannot read " + what + " " + path.string());
  }
}

fs::path Absolute(const fs::path& p) { return fs::absolute(p).lexically_normal(); }

bool IsPictureFile(const fs::path& p) {
  const std::string ext = Lower(p.extension().string());
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

// Where in the pack a problem is; every error message starts with it.
struct Where {
  std::string file;
  int config_index = 0;
  std::string category;  // empty until `name` is read
  std::optional<Split> split;
  std::optional<int> task;
  std::string field;

  Where With(std::string f) const {
    Where w = *this;
    w.field = std::move(f);
    return w;
  }

  [[noreturn]] void Fail(const std::string& what) const {
    std::ostringstream m;
    m << "asset pack: " << file << ": category ";
    if (!category.empty()) m << Quoted(category) << " ";
    m << "(config " << config_index << ")";
    if (split) m << ", split " << Quoted(SplitName(*split));
    if (task) m << ", task " << *task;
    if (!field.empty()) m << ", field " << Quoted(field);
    m << ": " << what;
    throw std::runtime_error(m.str());
  }
};

// Rejects keys of `map` outside `valid`.
void CheckKeys(const YAML::Node& map, const std::vector<std::string>& valid, const Where& where,
               const std::string& prefix) {
  for (const auto& kv : map) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("<non-scalar>");
    if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
      std::string list;
      for (const auto& v : valid) list += (list.empty() ? "" : ", ") + v;
      where.With(prefix + key).Fail("unknown key " + Quoted(key) + "; valid: " + list);
    }
  }
}

// A non-empty string scalar (trimmed).
std::string NonEmptyString(const YAML::Node& node, const Where& where, const std::string& valid) {
  if (!node.IsDefined() || !node.IsScalar()) {
    where.Fail(std::string(node.IsDefined() && node.IsNull() ? "is empty" : "is not a string") +
               "; valid: " + valid);
  }
  std::string s = Trim(node.Scalar());
  if (s.empty()) where.Fail("is empty; valid: " + valid);
  return s;
}

CubeColor ParseColour(const YAML::Node& node, const Where& where) {
  CubeColor colour;
  if (node.IsScalar()) {
    const std::string name = Lower(Trim(node.Scalar()));
    for (const auto& p : kPalette) {
      if (name == p.name) {
        colour.name = p.name;
        colour.rgb = Eigen::Vector3f(p.r, p.g, p.b);
        return colour;
      }
    }
    where.Fail("unknown colour " + Quoted(node.Scalar()) + "; valid: " + kValidColours);
  }
  if (!node.IsSequence() || node.size() != 3) {
    where.Fail("is neither a colour name nor 3 numbers; valid: " + std::string(kValidColours));
  }
  std::array<double, 3> c{};
  for (std::size_t k = 0; k < 3; ++k) {
    double v = 0;
    if (!node[k].IsScalar() || !YAML::convert<double>::decode(node[k], v) || !std::isfinite(v) ||
        v < 0 || v > 1) {
      where.Fail("component " + std::to_string(k) + " " +
                 Quoted(node[k].IsScalar() ? node[k].Scalar() : std::string("<not a number>")) +
                 " is not a number in [0, 1]; valid: " + kValidColours);
    }
    c[k] = v;
  }
  colour.rgb =
      Eigen::Vector3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]));
  for (const auto& p : kPalette) {
    if (colour.rgb == Eigen::Vector3f(p.r, p.g, p.b)) {
      colour.name = p.name;
      return colour;
    }
  }
  char name[64];
  std::snprintf(name, sizeof name, "rgb(%.3f,%.3f,%.3f)", c[0], c[1], c[2]);
  colour.name = name;
  return colour;
}

struct Phrasings {
  std::string literal;
  std::string knowledge;
};

// ref_exp.json of one category: entry key -> phrasings.
using RefExp = std::map<std::string, Phrasings>;

RefExp ParseRefExp(const std::string& bytes, const Where& where) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::parse_error& e) {
    where.Fail(std::string("malformed JSON: ") + e.what() +
               "; valid: an object mapping picture file stems to [literal, knowledge]");
  }
  const char* valid =
      "valid: an object mapping a picture's file stem or file name to [literal, knowledge, ...] "
      "or {\"literal\": ..., \"knowledge\": ...}, non-empty strings";
  if (!json.is_object()) where.Fail(std::string("is not a JSON object; ") + valid);
  RefExp out;
  for (const auto& [key, value] : json.items()) {
    const Where at = where.With(key);
    const auto text = [&](const nlohmann::json& v, const std::string& what) {
      if (!v.is_string() || Trim(v.get<std::string>()).empty()) {
        at.Fail(what + " is not a non-empty string: " + v.dump() + "; " + valid);
      }
      return Trim(v.get<std::string>());
    };
    Phrasings p;
    if (value.is_array()) {
      if (value.size() < 2) {
        at.Fail("has " + std::to_string(value.size()) + " phrasings; " + valid);
      }
      p.literal = text(value[0], "entry 0");
      p.knowledge = text(value[1], "entry 1");
    } else if (value.is_object()) {
      if (!value.contains("literal") || !value.contains("knowledge")) {
        at.Fail(std::string("lacks \"literal\" or \"knowledge\"; ") + valid);
      }
      p.literal = text(value["literal"], "\"literal\"");
      p.knowledge = text(value["knowledge"], "\"knowledge\"");
    } else {
      at.Fail("is " + value.dump() + "; " + valid);
    }
    out[key] = p;
  }
  return out;
}

// One category being loaded.
struct CategoryInput {
  fs::path root;    // the pack
  fs::path images;  // root/images
  fs::path folder;  // images/{i}_{name}
  int index = 0;
  std::string name;
  std::optional<RefExp> ref_exp;
};

struct ResolvedPicture {
  fs::path path;             // absolute, normalised
  std::string written_path;  // as the config wrote it; empty if from the folder listing
};

std::array<ResolvedPicture, 3> ResolveTableImages(const YAML::Node& node, const CategoryInput& in,
                                                  const Where& where) {
  std::array<ResolvedPicture, 3> out;
  if (!node.IsSequence() || node.size() != 3) {
    where.Fail("has " +
               std::string(node.IsSequence() ? std::to_string(node.size()) : "no list of") +
               " entries; valid: 3 entries {path: P}, slot order (image-left first)");
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const Where at = where.With("table_images[" + std::to_string(k) + "].path");
    const YAML::Node entry = node[k];
    if (!entry.IsMap() || !entry["path"]) {
      at.Fail(
          "is missing; valid: an entry {path: P}, P a picture file relative to the pack's "
          "images/ folder, to the pack, or absolute");
    }
    CheckKeys(entry, {"path"}, where, "table_images[" + std::to_string(k) + "].");
    const std::string written = NonEmptyString(entry["path"], at, "a picture file path");
    const fs::path p(written);
    std::vector<fs::path> tried;
    if (p.is_absolute()) {
      tried.push_back(p);
    } else {
      for (const fs::path& t : {in.images / p, in.root / p, in.folder / p.filename()}) {
        if (std::find(tried.begin(), tried.end(), t.lexically_normal()) == tried.end()) {
          tried.push_back(t.lexically_normal());
        }
      }
    }
    std::optional<fs::path> found;
    for (const auto& t : tried) {
      std::error_code ec;
      if (fs::is_regular_file(t, ec)) {
        found = t;
        break;
      }
    }
    if (!found) {
      std::string list;
      for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t.string();
      at.Fail("picture file " + Quoted(written) + " does not exist; tried: " + list);
    }
    out[k] = {Absolute(*found), written};
  }
  return out;
}

std::array<ResolvedPicture, 3> ListFolderPictures(const CategoryInput& in, const Where& where) {
  const std::string prefix = std::string(SplitName(*where.split)) + "_";
  std::error_code ec;
  if (!fs::is_directory(in.folder, ec)) {
    where.Fail("is absent and the images folder " + in.folder.string() +
               " does not exist; valid: 3 table_images entries, or that folder holding " + prefix +
               "* pictures");
  }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(in.folder)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind(prefix, 0) == 0 && IsPictureFile(e.path())) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  if (names.size() != 3) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    where.Fail("is absent and " + in.folder.string() + " holds " + std::to_string(names.size()) +
               " " + prefix + "* pictures (" + (list.empty() ? "none" : list) +
               "); valid: exactly 3 (.png, .jpg, .jpeg), or 3 table_images entries");
  }
  std::array<ResolvedPicture, 3> out;
  for (std::size_t k = 0; k < 3; ++k) out[k] = {Absolute(in.folder / names[k]), ""};
  return out;
}

std::optional<Phrasings> LookUpRefExp(const CategoryInput& in, const ResolvedPicture& picture) {
  if (!in.ref_exp) return std::nullopt;
  for (const std::string& key :
       {picture.path.filename().string(), picture.path.stem().string(), picture.written_path}) {
    if (key.empty()) continue;
    const auto it = in.ref_exp->find(key);
    if (it != in.ref_exp->end()) return it->second;
  }
  return std::nullopt;
}

std::string RelativeToPack(const fs::path& picture, const fs::path& root) {
  const fs::path rel = picture.lexically_relative(Absolute(root));
  if (rel.empty() || *rel.begin() == "..") return picture.generic_string();
  return rel.generic_string();
}

Scene ParseScene(const YAML::Node& node, Split split, const CategoryInput& in, Where where,
                 Fnv1a64& hash) {
  where.split = split;
  if (!node.IsMap()) {
    where.Fail(
        "is not a mapping; valid: a mapping with cube_colors, table_images, "
        "task_referring_expressions");
  }
  CheckKeys(node, {"cube_colors", "table_images", "task_referring_expressions"}, where, "");

  Scene scene;
  scene.category = in.name;
  scene.category_index = in.index;
  scene.split = split;

  // Cubes.
  const YAML::Node colours = node["cube_colors"];
  const Where colours_at = where.With("cube_colors");
  if (!colours) colours_at.Fail(std::string("is missing; valid: ") + kValidColours);
  if (!colours.IsSequence() || colours.size() != 4) {
    colours_at.Fail("has " +
                    (colours.IsSequence() ? std::to_string(colours.size()) + " entries"
                                          : std::string("no list")) +
                    "; valid: " + kValidColours);
  }
  for (std::size_t k = 0; k < 4; ++k) {
    scene.cubes[k] = ParseColour(colours[k], where.With("cube_colors[" + std::to_string(k) + "]"));
    for (std::size_t j = 0; j < k; ++j) {
      if (scene.cubes[j].name == scene.cubes[k].name) {
        colours_at.Fail("colour " + Quoted(scene.cubes[k].name) + " appears at slots " +
                        std::to_string(j) + " and " + std::to_string(k) +
                        "; valid: " + kValidColours);
      }
    }
  }

  // Referring expressions.
  const YAML::Node exprs = node["task_referring_expressions"];
  const Where exprs_at = where.With("task_referring_expressions");
  if (!exprs) exprs_at.Fail(std::string("is missing; valid: ") + kValidExpressions);
  if (!exprs.IsSequence() || exprs.size() != kTasksPerScene) {
    exprs_at.Fail(
        "has " +
        (exprs.IsSequence() ? std::to_string(exprs.size()) + " entries" : std::string("no list")) +
        "; valid: " + kValidExpressions);
  }
  std::array<std::pair<std::string, std::string>, kTasksPerScene> pairs;
  for (int t = 0; t < kTasksPerScene; ++t) {
    Where at = exprs_at.With("task_referring_expressions[" + std::to_string(t) + "]");
    at.task = t;
    const YAML::Node pair = exprs[t];
    if (!pair.IsSequence() || pair.size() != 2 || !pair[0].IsScalar() || !pair[1].IsScalar()) {
      at.Fail("is not a pair of 2 strings; valid: [cube phrase, picture phrase]");
    }
    pairs[t].first = NonEmptyString(pair[0], at.With(at.field + "[0]"), "a cube phrase");
    pairs[t].second = NonEmptyString(pair[1], at.With(at.field + "[1]"), "a picture phrase");
  }

  // Pictures.
  const YAML::Node table = node["table_images"];
  const Where table_at = where.With("table_images");
  const std::array<ResolvedPicture, 3> files =
      table ? ResolveTableImages(table, in, table_at) : ListFolderPictures(in, table_at);
  for (int d = 0; d < 3; ++d) {
    for (int e = 0; e < d; ++e) {
      if (files[e].path == files[d].path) {
        table_at.Fail("slots " + std::to_string(e) + " and " + std::to_string(d) +
                      " are the same picture " + files[d].path.string() +
                      "; valid: 3 different pictures");
      }
    }
    Picture& picture = scene.pictures[d];
    picture.id = in.name + "/" + SplitName(split) + "/" + files[d].path.stem().string();
    picture.source = nlohmann::json{{"file", files[d].path.string()}};
    if (const auto p = LookUpRefExp(in, files[d])) {
      picture.literal = p->literal;
      picture.knowledge = p->knowledge;
    } else {
      // Positional: the first two distinct phrases of this slot, in task order.
      std::vector<std::string> distinct;
      for (int t = d; t < kTasksPerScene; t += 3) {
        if (std::find(distinct.begin(), distinct.end(), pairs[t].second) == distinct.end()) {
          distinct.push_back(pairs[t].second);
        }
      }
      picture.literal = distinct.at(0);
      picture.knowledge = distinct.size() > 1 ? distinct[1] : std::string();
    }
    hash.Add(RelativeToPack(files[d].path, in.root));
  }

  // Tasks.
  for (int t = 0; t < kTasksPerScene; ++t) {
    Task& task = scene.tasks[t];
    task.id = TaskId{split, in.name, t};
    task.cube_phrase = pairs[t].first;
    task.picture_phrase = pairs[t].second;
    task.cube_by_colour =
        ContainsWord(Lower(task.cube_phrase), scene.cubes[task.id.cube_slot()].name);
    task.picture_literal = task.picture_phrase == scene.pictures[task.id.picture_slot()].literal;
    task.instruction = MakeInstruction(task.cube_phrase, task.picture_phrase);
  }
  return scene;
}

// configs/config_{i}.yaml -> i, or nullopt for other file names. Throws for an
// index outside 0..23 or written with leading zeros.
std::optional<int> ConfigIndex(const fs::path& file) {
  const std::string name = file.filename().string();
  const std::string head = "config_", tail = ".yaml";
  if (name.size() <= head.size() + tail.size() || name.rfind(head, 0) != 0 ||
      name.compare(name.size() - tail.size(), tail.size(), tail) != 0) {
    return std::nullopt;
  }
  const std::string digits = name.substr(head.size(), name.size() - head.size() - tail.size());
  if (!std::all_of(digits.begin(), digits.end(),
                   [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return std::nullopt;
  }
  const bool canonical = digits.size() <= 2 && (digits.size() == 1 || digits[0] != '0');
  const int index = canonical ? std::stoi(digits) : -1;
  if (index < 0 || index >= kNumCategories) {
    throw std::runtime_error("asset pack: " + file.string() + ": config index " + Quoted(digits) +
                             " is not a category index; valid: config_0.yaml .. config_" +
                             std::to_string(kNumCategories - 1) + ".yaml");
  }
  return index;
}

}  // namespace

Catalog LoadAssetPack(const std::string& dir) {
  std::error_code ec;
  const fs::path root(dir);
  if (dir.empty() || !fs::is_directory(root, ec)) {
    throw std::runtime_error("asset pack: folder " + Quoted(dir) +
                             " does not exist or is not a folder; valid: " + kLayout);
  }
  const fs::path configs = root / "configs";
  if (!fs::is_directory(configs, ec)) {
    throw std::runtime_error("asset pack: " + dir + " has no configs/ folder (" + configs.string() +
                             "); valid: " + kLayout);
  }
  const fs::path images = root / "images";
  if (!fs::is_directory(images, ec)) {
    throw std::runtime_error("asset pack: " + dir + " has no images/ folder (" + images.string() +
                             "); valid: " + kLayout);
  }

  std::map<int, fs::path> config_files;
  for (const auto& e : fs::directory_iterator(configs)) {
    if (!e.is_regular_file()) continue;
    if (const auto index = ConfigIndex(e.path())) config_files[*index] = e.path();
  }
  if (config_files.empty()) {
    throw std::runtime_error("asset pack: " + configs.string() +
                             " holds no config_{i}.yaml; valid: " + kLayout);
  }

  Catalog catalog;
  catalog.source = dir;
  Fnv1a64 hash;
  std::map<std::string, int> names;  // category -> config index
  for (const auto& [index, file] : config_files) {
    Where where;
    where.file = file.string();
    where.config_index = index;
    const std::string bytes = ReadPackFile(file, "config");
    hash.Add(file.filename().string());
    hash.Add(bytes);

    YAML::Node loaded;
    try {
      loaded = YAML::Load(bytes);
    } catch (const YAML::ParserException& e) {
      where.Fail("not valid YAML: line " + std::to_string(e.mark.line + 1) + ", column " +
                 std::to_string(e.mark.column + 1) + ": " + e.msg);
    }
    const YAML::Node& doc = loaded;  // const: look-ups never insert
    if (!doc.IsMap()) where.Fail("is not a YAML mapping; valid: a mapping with name, train, test");
    CheckKeys(doc, {"name", "train", "test"}, where, "");

    CategoryInput in;
    in.root = root;
    in.images = images;
    in.index = index;
    const Where name_at = where.With("name");
    if (!doc["name"]) name_at.Fail("is missing; valid: the category name, e.g. name: \"animal\"");
    in.name = NonEmptyString(doc["name"], name_at, "the category name, e.g. name: \"animal\"");
    if (in.name.find('/') != std::string::npos) {
      name_at.Fail(Quoted(in.name) +
                   " contains '/'; valid: a name without '/' (task ids are "
                   "split/category/index)");
    }
    if (const auto it = names.find(in.name); it != names.end()) {
      name_at.Fail(Quoted(in.name) + " is also the name of config " + std::to_string(it->second) +
                   "; valid: a name used by one config only");
    }
    names[in.name] = index;
    where.category = in.name;
    in.folder = images / (std::to_string(index) + "_" + in.name);

    const fs::path ref_path = in.folder / "ref_exp.json";
    if (fs::is_regular_file(ref_path, ec)) {
      const std::string ref_bytes = ReadPackFile(ref_path, "ref_exp.json");
      Where ref_at = where;
      ref_at.file = ref_path.string();
      in.ref_exp = ParseRefExp(ref_bytes, ref_at);
      hash.Add(ref_bytes);
    } else {
      hash.Add("");
    }

    for (const Split split : {Split::kTrain, Split::kTest}) {
      const YAML::Node section = doc[SplitName(split)];
      if (!section) {
        Where at = where;
        at.split = split;
        at.Fail("section is missing; valid: both a train: and a test: mapping");
      }
      catalog.scenes.push_back(ParseScene(section, split, in, where, hash));
    }
  }
  catalog.version = "asset-pack:" + hash.Hex();
  return catalog;
}

}  // namespace wiser::tasks
