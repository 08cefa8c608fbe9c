#include "tasks/catalog.h"
#include "common/text.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace wiser::tasks {
namespace {

using nlohmann::json;

// The category order is part of the benchmark: category i uses colour
// permutation i, and results are compared per category across catalogs.
constexpr std::array<const char*, kNumCategories> kCategoryNames = {
    "country",     "number",      "animal",      "logo",      "fruit",        "vegetable",
    "food",        "electronics", "instruments", "furniture", "sports",       "vehicles",
    "clothing",    "tools",       "landscape",   "shapes",    "traffic_sign", "animal_extra",
    "kitchenware", "weather",     "num_extra",   "building",  "office",       "food_extra"};

// Slot order of the base colours; permutation i of these gives category i.
constexpr const auto& kColours = kCubePalette;
constexpr double kRgbTolerance = 1e-6;

constexpr std::array<Split, 2> kSplits = {Split::kTrain, Split::kTest};
constexpr const char* kSourceKinds[] = {"emoji", "text", "shape", "flag", "file"};

using common::Join;

std::string WithThe(const std::string& phrase) {
  return phrase.starts_with("the ") ? phrase : "the " + phrase;
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }

std::vector<std::string> QuoteAll(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const auto& s : items) out.push_back(Quote(s));
  return out;
}

// Colour names of `split` in slot order (before permutation).
std::vector<std::string> BaseColours(Split split) {
  std::vector<std::string> out;
  const int first = split == Split::kTrain ? 0 : 4;
  for (int i = 0; i < 4; ++i) out.push_back(kColours[first + i].name);
  return out;
}

std::vector<std::string> AllColourNames() {
  std::vector<std::string> out;
  for (const auto& c : kColours) out.push_back(c.name);
  return out;
}

// Permutation `index` of {0,1,2,3} in lexicographic order (the order of
// Python's itertools.permutations).
std::array<int, 4> Permutation(int index) {
  std::array<int, 4> p = {0, 1, 2, 3};
  for (int i = 0; i < index; ++i) std::next_permutation(p.begin(), p.end());
  return p;
}

// Lower-case words of `text` (runs of letters and digits).
std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c)) {
      word += static_cast<char>(std::tolower(c));
    } else if (!word.empty()) {
      words.push_back(word);
      word.clear();
    }
  }
  if (!word.empty()) words.push_back(word);
  return words;
}

// Colour names that appear as whole words in `text`, in table order.
std::vector<std::string> ColourWords(const std::string& text) {
  const auto words = Words(text);
  std::vector<std::string> found;
  for (const auto& c : kColours) {
    if (std::find(words.begin(), words.end(), c.name) != words.end()) found.push_back(c.name);
  }
  return found;
}

// Where in the file a problem is; printed as
// "category 'animal', split 'test', task 4, field 'picture'".
struct Where {
  std::string category;
  std::optional<Split> split;
  std::string item;  // "task 4", "picture 1", "cube 2" or empty
  std::string field;
  std::string path;  // JSON path, e.g. categories[2].test.tasks[4].picture

  Where Field(const std::string& name) const {
    Where w = *this;
    w.field = name;
    w.path = path.empty() ? name : path + "." + name;
    return w;
  }
  Where Item(const std::string& array, int i, const std::string& what) const {
    Where w = *this;
    w.item = what + " " + std::to_string(i);
    w.field.clear();
    const std::string base = array.empty() ? path : path.empty() ? array : path + "." + array;
    w.path = base + "[" + std::to_string(i) + "]";
    return w;
  }
};

// Errors name the source, the place, what is wrong and what is valid.
class Checker {
 public:
  explicit Checker(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const Where& where, const std::string& what,
                         const std::string& valid) const {
    std::vector<std::string> parts;
    if (!where.category.empty()) parts.push_back("category " + Quote(where.category));
    if (where.split) parts.push_back(std::string("split '") + SplitName(*where.split) + "'");
    if (!where.item.empty()) parts.push_back(where.item);
    if (!where.field.empty()) parts.push_back("field " + Quote(where.field));
    std::string msg = "catalog: " + source_ + ": ";
    if (!parts.empty()) msg += Join(parts) + ": ";
    msg += what;
    if (!valid.empty()) msg += "; valid: " + valid;
    throw std::runtime_error(msg);
  }

  // `object` must be a JSON object whose keys are all in `keys` and that
  // has every key in `keys` (all our keys are required).
  void Keys(const json& object, const Where& where, const std::vector<std::string>& keys) const {
    if (!object.is_object()) {
      Fail(where, std::string("expected an object, got ") + object.type_name(),
           "an object with keys " + Join(keys));
    }
    for (const auto& [key, value] : object.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        const Where w = where.Field(key);
        Fail(w, "unknown key '" + w.path + "'", "keys " + Join(keys));
      }
    }
    for (const auto& key : keys) {
      if (!object.contains(key)) {
        const Where w = where.Field(key);
        Fail(w, "missing field '" + w.path + "'", "keys " + Join(keys) + " (all required)");
      }
    }
  }

  const json& Array(const json& value, const Where& where, size_t size,
                    const std::string& of) const {
    if (!value.is_array()) {
      Fail(where, std::string("expected an array, got ") + value.type_name(),
           "an array of " + std::to_string(size) + " " + of);
    }
    if (value.size() != size) {
      Fail(where,
           "expected " + std::to_string(size) + " entries, got " + std::to_string(value.size()),
           "exactly " + std::to_string(size) + " " + of);
    }
    return value;
  }

  std::string String(const json& value, const Where& where, const std::string& of) const {
    if (!value.is_string()) {
      Fail(where, std::string("expected a string, got ") + value.type_name() + " " + value.dump(),
           "a non-empty string (" + of + ")");
    }
    std::string s = value.get<std::string>();
    if (s.empty()) Fail(where, "empty string", "a non-empty string (" + of + ")");
    return s;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

struct PhraseUse {
  std::string category;
  int picture = 0;
  std::string field;
};

struct Parser {
  explicit Parser(const std::string& source) : check(source) {}

  Checker check;
  std::map<Split, std::array<std::vector<std::string>, 4>> positional;
  std::map<std::string, std::string> picture_ids;      // id -> where first seen
  std::map<std::string, std::string> picture_sources;  // source JSON -> where first seen

  void Colours(const json& colours) {
    const Where where = Where{}.Field("colours");
    if (!colours.is_object()) {
      check.Fail(where, std::string("expected an object, got ") + colours.type_name(),
                 "an object mapping " + Join(AllColourNames()) + " to [r, g, b]");
    }
    for (const auto& [name, rgb] : colours.items()) {
      const auto it = std::find_if(kColours.begin(), kColours.end(),
                                   [&n = name](const PaletteColour& c) { return n == c.name; });
      Where wn;
      wn.field = "colours." + name;
      wn.path = wn.field;
      if (it == kColours.end())
        check.Fail(wn, "unknown colour '" + name + "'", Join(AllColourNames()));
      const float expected[3] = {it->r, it->g, it->b};
      bool ok = rgb.is_array() && rgb.size() == 3;
      for (size_t i = 0; ok && i < 3; ++i) {
        ok = rgb[i].is_number() && std::abs(rgb[i].get<double>() - expected[i]) <= kRgbTolerance;
      }
      if (!ok) {
        std::ostringstream want;
        want << "[" << expected[0] << ", " << expected[1] << ", " << expected[2] << "]";
        check.Fail(wn, "rgb " + rgb.dump() + " is not the benchmark's " + name,
                   want.str() + " (numbers in 0..1)");
      }
    }
    for (const auto& c : kColours) {
      if (!colours.contains(c.name)) {
        Where wn;
        wn.field = std::string("colours.") + c.name;
        check.Fail(wn, std::string("missing colour '") + c.name + "'",
                   "all of " + Join(AllColourNames()));
      }
    }
  }

  void Positional(const json& value) {
    const Where where = Where{}.Field("positional_phrases");
    check.Keys(value, where, {"train", "test"});
    std::map<std::string, std::string> seen;  // phrase -> "split slot k"
    for (Split split : kSplits) {
      const Where ws = where.Field(SplitName(split));
      const json& slots = check.Array(value[SplitName(split)], ws, 4, "arrays, one per cube slot");
      for (int slot = 0; slot < 4; ++slot) {
        Where wslot = ws;
        wslot.split = split;
        wslot = wslot.Item("", slot, "cube");
        wslot.field = "positional_phrases";
        const json& phrases = check.Array(slots[slot], wslot, 3, "phrases");
        for (const auto& p : phrases) {
          const std::string phrase = check.String(p, wslot, "a positional phrase");
          const auto colours = ColourWords(phrase);
          if (!colours.empty()) {
            check.Fail(
                wslot,
                "positional phrase '" + phrase + "' names the colour '" + colours.front() + "'",
                "phrases that name no colour (" + Join(AllColourNames()) + ")");
          }
          const std::string here =
              std::string(SplitName(split)) + " cube slot " + std::to_string(slot);
          if (auto it = seen.find(WithThe(phrase)); it != seen.end()) {
            check.Fail(wslot, "positional phrase '" + phrase + "' is also listed for " + it->second,
                       "12 different phrases per split, none shared between train and test");
          }
          seen[WithThe(phrase)] = here;
          positional[split][slot].push_back(phrase);
        }
      }
    }
  }

  void ParsePicture(const json& value, const Where& where, Picture& out) {
    check.Keys(value, where, {"id", "source", "literal", "knowledge"});
    out.id = check.String(value["id"], where.Field("id"), "a picture id");
    for (char ch : out.id) {
      const unsigned char c = static_cast<unsigned char>(ch);
      if (!(std::islower(c) || std::isdigit(c) || c == '_')) {
        check.Fail(where.Field("id"),
                   "picture id '" + out.id + "' has the character '" + std::string(1, ch) + "'",
                   "lower-case letters, digits and '_'");
      }
    }
    const std::string here =
        "category '" + where.category + "', split '" + SplitName(*where.split) + "', " + where.item;
    if (auto [it, fresh] = picture_ids.emplace(out.id, here); !fresh) {
      check.Fail(where.Field("id"), "picture id '" + out.id + "' is already used by " + it->second,
                 "ids unique over the whole catalog");
    }

    const Where wsrc = where.Field("source");
    const json& src = value["source"];
    if (!src.is_object()) {
      check.Fail(wsrc, std::string("expected an object, got ") + src.type_name(),
                 "an object with exactly one of emoji, text, shape, flag, file");
    }
    std::vector<std::string> kinds;
    for (const char* kind : kSourceKinds) {
      if (src.contains(kind)) kinds.push_back(kind);
    }
    if (kinds.size() != 1) {
      check.Fail(
          wsrc,
          "source " + src.dump() + " has " +
              (kinds.empty() ? std::string("no picture kind")
                             : std::to_string(kinds.size()) + " kinds (" + Join(kinds) + ")"),
          "exactly one of emoji, text, shape, flag, file");
    }
    out.source = src;
    if (auto [it, fresh] = picture_sources.emplace(src.dump(), here); !fresh) {
      check.Fail(wsrc, "source " + src.dump() + " is already used by " + it->second,
                 "every picture drawn from a different source");
    }
    out.literal = check.String(value["literal"], where.Field("literal"), "the literal phrasing");
    out.knowledge =
        check.String(value["knowledge"], where.Field("knowledge"), "the world-knowledge phrasing");
  }

  // Classifies a task's cube phrase; returns true for a colour phrase.
  bool CubePhrase(const std::string& phrase, const Scene& scene, int slot, const Where& where) {
    const auto& own = positional[scene.split][slot];
    if (std::find(own.begin(), own.end(), phrase) != own.end()) return false;
    const std::string colour = scene.cubes[slot].name;
    const std::string valid = "a colour phrase naming '" + colour + "' (the colour of cube slot " +
                              std::to_string(slot) + ") and no other colour, or one of the " +
                              SplitName(scene.split) + " positional phrases for slot " +
                              std::to_string(slot) + " (" + Join(QuoteAll(own)) + ")";
    for (Split split : kSplits) {
      for (int s = 0; s < 4; ++s) {
        const auto& list = positional[split][s];
        if (std::find(list.begin(), list.end(), phrase) == list.end()) continue;
        if (split != scene.split) {
          check.Fail(where,
                     "'" + phrase + "' is a " + SplitName(split) + " positional phrase; a " +
                         SplitName(scene.split) + " scene may not use it",
                     valid);
        }
        check.Fail(where,
                   "'" + phrase + "' is the positional phrase of cube slot " + std::to_string(s) +
                       ", not of slot " + std::to_string(slot),
                   valid);
      }
    }
    const auto colours = ColourWords(phrase);
    if (colours.size() != 1 || colours.front() != colour) {
      check.Fail(where,
                 "'" + phrase + "' " +
                     (colours.empty() ? std::string("names no colour and is no positional phrase")
                                      : "names " + Join(QuoteAll(colours)) + ", but cube slot " +
                                            std::to_string(slot) + " is '" + colour + "'"),
                 valid);
    }
    return true;
  }

  void SceneBody(const json& value, Where where, Scene& scene) {
    check.Keys(value, where, {"cubes", "pictures", "tasks"});

    // Cubes and the permutation rule.
    const Where wc = where.Field("cubes");
    const json& cubes = check.Array(value["cubes"], wc, 4, "colour names, image-left first");
    const auto perm = Permutation(scene.category_index);
    const auto base = BaseColours(scene.split);
    std::vector<std::string> expected, got;
    for (int i = 0; i < 4; ++i) {
      expected.push_back(base[perm[i]]);
      Where w = where.Item("cubes", i, "cube");
      w.field = "cubes";
      const std::string name = check.String(cubes[i], w, "a colour name");
      const auto it = std::find_if(kColours.begin(), kColours.end(),
                                   [&n = name](const PaletteColour& c) { return n == c.name; });
      if (it == kColours.end()) {
        check.Fail(w, "unknown colour '" + name + "'", Join(AllColourNames()));
      }
      scene.cubes[i] = CubeColor{name, Eigen::Vector3f(it->r, it->g, it->b)};
      got.push_back(name);
    }
    for (int i = 0; i < 4; ++i) {
      if (got[i] == expected[i]) continue;
      Where w = where.Item("cubes", i, "cube");
      w.field = "cubes";
      check.Fail(w,
                 "colour '" + got[i] + "' breaks the colour rule: expected [" + Join(expected) +
                     "], got [" + Join(got) + "]",
                 "permutation " + std::to_string(scene.category_index) + " of [" + Join(base) +
                     "] (category index = permutation index, in itertools.permutations order)");
    }

    // Pictures.
    const json& pictures =
        check.Array(value["pictures"], where.Field("pictures"), 3, "pictures, image-left first");
    std::map<std::string, std::string> phrasing_owner;
    for (int i = 0; i < 3; ++i) {
      const Where wp = where.Item("pictures", i, "picture");
      Picture& p = scene.pictures[i];
      ParsePicture(pictures[i], wp, p);
      for (const auto& [field, text] : {std::pair<std::string, std::string>{"literal", p.literal},
                                        {"knowledge", p.knowledge}}) {
        const std::string here = "picture " + std::to_string(i) + " " + field;
        if (auto [it, fresh] = phrasing_owner.emplace(WithThe(text), here); !fresh) {
          check.Fail(wp.Field(field), "phrasing '" + text + "' duplicates " + it->second,
                     "6 different phrasings per scene, so a task's picture phrase names one "
                     "picture");
        }
      }
    }

    // Tasks.
    const json& tasks = check.Array(value["tasks"], where.Field("tasks"), kTasksPerScene,
                                    "tasks, index = 3 * cube_slot + picture_slot");
    int by_colour = 0, literal = 0;
    for (int i = 0; i < kTasksPerScene; ++i) {
      const Where wt = where.Item("tasks", i, "task");
      check.Keys(tasks[i], wt, {"index", "cube", "picture"});
      const json& index = tasks[i]["index"];
      if (!index.is_number_integer() || index.get<int64_t>() != i) {
        check.Fail(
            wt.Field("index"),
            "index " + index.dump() + " at position " + std::to_string(i) + " of the task list",
            "the task's position, " + std::to_string(i) + " (tasks listed in order)");
      }
      Task& t = scene.tasks[i];
      t.id = TaskId{scene.split, scene.category, i};
      const int cube_slot = t.id.cube_slot();
      const int picture_slot = t.id.picture_slot();

      t.cube_phrase = check.String(tasks[i]["cube"], wt.Field("cube"), "a cube phrase");
      t.cube_by_colour = CubePhrase(t.cube_phrase, scene, cube_slot, wt.Field("cube"));

      const Where wpic = wt.Field("picture");
      t.picture_phrase = check.String(tasks[i]["picture"], wpic, "a picture phrase");
      const Picture& pic = scene.pictures[picture_slot];
      if (t.picture_phrase == pic.literal) {
        t.picture_literal = true;
      } else if (t.picture_phrase == pic.knowledge) {
        t.picture_literal = false;
      } else {
        std::string what = "'" + t.picture_phrase + "' is neither phrasing of picture " +
                           std::to_string(picture_slot) + " ('" + pic.literal + "', '" +
                           pic.knowledge + "')";
        if (auto it = phrasing_owner.find(WithThe(t.picture_phrase)); it != phrasing_owner.end()) {
          what += "; it is the " + it->second;
        }
        check.Fail(wpic, what,
                   "one of them (task " + std::to_string(i) + " places onto picture slot " +
                       std::to_string(picture_slot) + ")");
      }
      by_colour += t.cube_by_colour;
      literal += t.picture_literal;

      // Instructions are unique within a scene by construction: the index
      // fixes the cube and picture slot, and the phrase checks keep phrases
      // of different slots apart (also up to the "the " prefix).
      t.instruction = MakeInstruction(t.cube_phrase, t.picture_phrase);
    }
    const int half = kTasksPerScene / 2;
    if (by_colour != half) {
      check.Fail(where.Field("tasks"),
                 std::to_string(by_colour) + " tasks name the cube by colour and " +
                     std::to_string(kTasksPerScene - by_colour) + " by position",
                 "exactly 6 and 6");
    }
    if (literal != half) {
      check.Fail(where.Field("tasks"),
                 std::to_string(literal) + " tasks use a literal picture phrase and " +
                     std::to_string(kTasksPerScene - literal) + " a world-knowledge one",
                 "exactly 6 and 6");
    }
  }

  // Test scenes must share no picture phrasing with any training scene.
  // (Ids and sources are unique over the whole catalog, colours follow the
  // permutation rule, positional phrases are disjoint by list and colour
  // phrases name the split's colours, so those cannot overlap either.)
  void TrainTestOverlap(const std::vector<Scene>& scenes) {
    std::map<std::string, std::string> train;
    for (const auto& s : scenes) {
      if (s.split != Split::kTrain) continue;
      for (int i = 0; i < 3; ++i) {
        const std::string here =
            "category '" + s.category + "', split 'train', picture " + std::to_string(i);
        train.emplace(WithThe(s.pictures[i].literal), here + " literal");
        train.emplace(WithThe(s.pictures[i].knowledge), here + " knowledge");
      }
    }
    for (const auto& s : scenes) {
      if (s.split != Split::kTest) continue;
      for (int i = 0; i < 3; ++i) {
        for (const auto& [field, text] :
             {std::pair<std::string, std::string>{"literal", s.pictures[i].literal},
              {"knowledge", s.pictures[i].knowledge}}) {
          if (auto it = train.find(WithThe(text)); it != train.end()) {
            Where w;
            w.category = s.category;
            w.split = Split::kTest;
            w = w.Item("pictures", i, "picture").Field(field);
            check.Fail(w, "phrasing '" + text + "' is also used in training (" + it->second + ")",
                       "test phrasings that no training scene uses");
          }
        }
      }
    }
  }

  Catalog Run(const json& root) {
    check.Keys(
        root, Where{},
        {"schema_version", "catalog_version", "colours", "positional_phrases", "categories"});
    const json& schema = root["schema_version"];
    if (!schema.is_number_integer() || schema.get<int64_t>() != 1) {
      check.Fail(Where{}.Field("schema_version"),
                 "schema_version " + schema.dump() + " is not supported", "1");
    }
    Catalog catalog;
    catalog.source = check.source();
    catalog.version = check.String(root["catalog_version"], Where{}.Field("catalog_version"),
                                   "the catalog version");
    Colours(root["colours"]);
    Positional(root["positional_phrases"]);

    std::vector<std::string> names(kCategoryNames.begin(), kCategoryNames.end());
    const json& categories = check.Array(root["categories"], Where{}.Field("categories"),
                                         kNumCategories, "categories: " + Join(names));
    std::set<std::string> seen;
    for (int k = 0; k < kNumCategories; ++k) {
      Where wk = Where{}.Item("categories", k, "category");
      check.Keys(categories[k], wk, {"name", "train", "test"});
      const std::string name =
          check.String(categories[k]["name"], wk.Field("name"), "a category name");
      if (!seen.insert(name).second) {
        check.Fail(wk.Field("name"), "duplicate category name '" + name + "'",
                   "each of " + Join(names) + " once, in this order");
      }
      if (name != kCategoryNames[k]) {
        check.Fail(wk.Field("name"),
                   "category " + std::to_string(k) + " is '" + name + "', expected '" +
                       kCategoryNames[k] + "'",
                   Join(names) + " (in this order)");
      }
      for (Split split : kSplits) {
        Scene scene;
        scene.category = name;
        scene.category_index = k;
        scene.split = split;
        Where ws = wk.Field(SplitName(split));
        ws.category = name;
        ws.split = split;
        ws.item.clear();
        ws.field.clear();
        SceneBody(categories[k][SplitName(split)], ws, scene);
        catalog.scenes.push_back(std::move(scene));
      }
    }
    TrainTestOverlap(catalog.scenes);
    return catalog;
  }
};

}  // namespace

const char* SplitName(Split split) { return split == Split::kTrain ? "train" : "test"; }

Split ParseSplit(const std::string& name) {
  if (name == "train") return Split::kTrain;
  if (name == "test") return Split::kTest;
  throw std::invalid_argument("split '" + name + "' is not valid; valid: train, test");
}

std::string TaskId::ToString() const {
  return std::string(SplitName(split)) + "/" + category + "/" + std::to_string(index);
}

TaskId TaskId::Parse(const std::string& text) {
  const auto fail = [&](const std::string& why) -> TaskId {
    throw std::invalid_argument("task id '" + text + "': " + why +
                                "; valid: split/category/index with split train or test, a "
                                "category name and index 0..11, e.g. test/animal/4");
  };
  std::vector<std::string> parts;
  std::string part;
  for (char c : text) {
    if (c == '/') {
      parts.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  parts.push_back(part);
  if (parts.size() != 3)
    return fail("expected 3 parts separated by '/', got " + std::to_string(parts.size()));
  TaskId id;
  if (parts[0] == "train") {
    id.split = Split::kTrain;
  } else if (parts[0] == "test") {
    id.split = Split::kTest;
  } else {
    return fail("unknown split '" + parts[0] + "'");
  }
  if (parts[1].empty()) return fail("empty category");
  for (char ch : parts[1]) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (!(std::islower(c) || std::isdigit(c) || c == '_')) {
      return fail("category '" + parts[1] + "' has the character '" + std::string(1, ch) + "'");
    }
  }
  id.category = parts[1];
  const std::string& idx = parts[2];
  const bool digits =
      !idx.empty() && idx.size() <= 2 && std::all_of(idx.begin(), idx.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c));
      });
  if (!digits || (idx.size() == 2 && idx[0] == '0') || std::stoi(idx) >= kTasksPerScene) {
    return fail("index '" + idx + "' is not 0..11");
  }
  id.index = std::stoi(idx);
  return id;
}

bool TaskId::operator<(const TaskId& o) const {
  return std::tie(split, category, index) < std::tie(o.split, o.category, o.index);
}

std::vector<std::string> Catalog::CategoryNames() const {
  std::vector<std::string> names;
  for (const auto& scene : scenes) {
    if (std::find(names.begin(), names.end(), scene.category) == names.end()) {
      names.push_back(scene.category);
    }
  }
  return names;
}

const Scene& Catalog::Find(Split split, const std::string& category) const {
  for (const auto& scene : scenes) {
    if (scene.split == split && scene.category == category) return scene;
  }
  throw std::out_of_range("catalog: unknown category '" + category + "' (split '" +
                          SplitName(split) + "') in " + source +
                          "; valid: " + Join(CategoryNames()));
}

const Task& Catalog::Find(const TaskId& id) const {
  const Scene& scene = Find(id.split, id.category);
  if (id.index < 0 || id.index >= kTasksPerScene) {
    throw std::out_of_range("catalog: task index " + std::to_string(id.index) + " of '" +
                            id.ToString() + "' is out of range in " + source + "; valid: 0..11");
  }
  return scene.tasks[id.index];
}

std::string MakeInstruction(const std::string& cube_phrase, const std::string& picture_phrase) {
  return "Pick up " + WithThe(cube_phrase) + " and place it onto " + WithThe(picture_phrase) + ".";
}

Catalog ParseCatalog(const nlohmann::json& json, const std::string& source) {
  Parser parser(source);
  return parser.Run(json);
}

Catalog LoadCatalog(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error("catalog: cannot open '" + path +
                             "'; valid: a readable catalog JSON file (see tasks/README.md)");
  }
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error("catalog: " + path + ": not valid JSON: " + e.what());
  }
  return ParseCatalog(json, path);
}

std::string BundledCatalogPath() {
  const char* file = std::getenv("WISER_CATALOG");
  if (file != nullptr && *file != '\0') return file;
  return std::string(WISER_SOURCE_DIR) + "/tasks/catalog.json";
}

}  // namespace wiser::tasks
