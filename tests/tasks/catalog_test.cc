#include "tasks/catalog.h"

#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace wiser::tasks {
namespace {

using nlohmann::json;
using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

const json& BundledJson() {
  static const json j = [] {
    std::ifstream in(BundledCatalogPath());
    if (!in) throw std::runtime_error("cannot open " + BundledCatalogPath());
    return json::parse(in);
  }();
  return j;
}

const Catalog& Bundled() {
  static const Catalog c = LoadCatalog(BundledCatalogPath());
  return c;
}

// The message ParseCatalog throws for `j`; fails the test if it accepts it.
std::string ErrorOf(const json& j) {
  try {
    ParseCatalog(j, "mutated.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "catalog was accepted";
  return "";
}

std::vector<std::string> CubeNames(const Scene& s) {
  std::vector<std::string> out;
  for (const auto& c : s.cubes) out.push_back(c.name);
  return out;
}

// ---------------------------------------------------------------- bundled

TEST(BundledCatalog, LoadsWithExpectedCounts) {
  const Catalog& c = Bundled();
  EXPECT_EQ(c.source, BundledCatalogPath());
  EXPECT_EQ(c.version, "wiser-catalog-1");
  ASSERT_EQ(c.scenes.size(), 48u);
  int tasks = 0;
  for (size_t i = 0; i < c.scenes.size(); ++i) {
    const Scene& s = c.scenes[i];
    EXPECT_EQ(s.category_index, static_cast<int>(i / 2));
    EXPECT_EQ(s.split, i % 2 == 0 ? Split::kTrain : Split::kTest);
    int colour = 0, literal = 0;
    for (int t = 0; t < kTasksPerScene; ++t) {
      const Task& task = s.tasks[t];
      EXPECT_EQ(task.id, (TaskId{s.split, s.category, t}));
      colour += task.cube_by_colour;
      literal += task.picture_literal;
      ++tasks;
    }
    EXPECT_EQ(colour, 6) << s.category;
    EXPECT_EQ(literal, 6) << s.category;
  }
  EXPECT_EQ(tasks, 576);
  EXPECT_THAT(
      c.CategoryNames(),
      ElementsAre("country", "number", "animal", "logo", "fruit", "vegetable", "food",
                  "electronics", "instruments", "furniture", "sports", "vehicles", "clothing",
                  "tools", "landscape", "shapes", "traffic_sign", "animal_extra", "kitchenware",
                  "weather", "num_extra", "building", "office", "food_extra"));
}

TEST(BundledCatalog, ColourPermutationsOfFirstAndLastCategory) {
  const Catalog& c = Bundled();
  EXPECT_THAT(CubeNames(c.Find(Split::kTrain, "country")),
              ElementsAre("red", "green", "blue", "yellow"));
  EXPECT_THAT(CubeNames(c.Find(Split::kTest, "country")),
              ElementsAre("purple", "orange", "cyan", "grey"));
  EXPECT_THAT(CubeNames(c.Find(Split::kTrain, "food_extra")),
              ElementsAre("yellow", "blue", "green", "red"));
  EXPECT_THAT(CubeNames(c.Find(Split::kTest, "food_extra")),
              ElementsAre("grey", "cyan", "orange", "purple"));
  const Scene& s = c.Find(Split::kTest, "food_extra");
  EXPECT_EQ(s.cubes[3].rgb, Eigen::Vector3f(0.706f, 0, 1));
  EXPECT_EQ(s.cubes[0].rgb, Eigen::Vector3f(0.157f, 0.157f, 0.157f));
  // All 24 orderings appear once.
  std::set<std::vector<std::string>> orders;
  for (const auto& scene : c.scenes) {
    if (scene.split == Split::kTrain) orders.insert(CubeNames(scene));
  }
  EXPECT_EQ(orders.size(), 24u);
}

TEST(BundledCatalog, TrainAndTestShareNothingVerbalOrVisual) {
  const Catalog& c = Bundled();
  std::map<Split, std::set<std::string>> cube_phrases, picture_phrases, sources, colours;
  std::set<std::string> all_ids;
  for (const auto& s : c.scenes) {
    for (const auto& p : s.pictures) {
      EXPECT_TRUE(all_ids.insert(p.id).second) << p.id;
      picture_phrases[s.split].insert({p.literal, p.knowledge});
      sources[s.split].insert(p.source.dump());
    }
    for (const auto& t : s.tasks) cube_phrases[s.split].insert(t.cube_phrase);
    for (const auto& cube : s.cubes) colours[s.split].insert(cube.name);
  }
  EXPECT_EQ(all_ids.size(), 144u);
  EXPECT_EQ(sources[Split::kTrain].size() + sources[Split::kTest].size(), 144u);
  for (auto* sets : {&cube_phrases, &picture_phrases, &sources, &colours}) {
    for (const auto& x : (*sets)[Split::kTrain])
      EXPECT_FALSE((*sets)[Split::kTest].contains(x)) << x;
  }
}

TEST(BundledCatalog, InstructionsAreUniqueAndAllPhraseKindsMeetEveryCell) {
  const Catalog& c = Bundled();
  // (cube slot, picture slot) -> seen (by_colour, literal) combinations.
  std::map<std::pair<int, int>, std::set<std::pair<bool, bool>>> combos;
  for (const auto& s : c.scenes) {
    std::set<std::string> instructions;
    for (const auto& t : s.tasks) {
      EXPECT_TRUE(instructions.insert(t.instruction).second) << t.instruction;
      combos[{t.id.cube_slot(), t.id.picture_slot()}].insert({t.cube_by_colour, t.picture_literal});
    }
  }
  ASSERT_EQ(combos.size(), 12u);
  for (const auto& [cell, seen] : combos) EXPECT_EQ(seen.size(), 4u);
}

TEST(BundledCatalog, TasksCarryTheirInstruction) {
  const Task& t = Bundled().Find(TaskId::Parse("train/country/0"));
  EXPECT_EQ(t.cube_phrase, "the red cube");
  EXPECT_TRUE(t.cube_by_colour);
  EXPECT_TRUE(t.picture_literal);
  EXPECT_EQ(t.instruction, "Pick up the red cube and place it onto the flag of France.");
  const Task& u = Bundled().Find(TaskId::Parse("train/country/1"));
  EXPECT_FALSE(u.cube_by_colour);
  EXPECT_FALSE(u.picture_literal);
  EXPECT_EQ(u.instruction,
            "Pick up the leftmost cube and place it onto the flag of the land of the rising sun.");
}

// ---------------------------------------------------------------- ids, splits, instructions

TEST(TaskIdTest, RoundTrip) {
  const TaskId id = TaskId::Parse("test/animal/4");
  EXPECT_EQ(id.split, Split::kTest);
  EXPECT_EQ(id.category, "animal");
  EXPECT_EQ(id.index, 4);
  EXPECT_EQ(id.cube_slot(), 1);
  EXPECT_EQ(id.picture_slot(), 1);
  EXPECT_EQ(id.ToString(), "test/animal/4");
  EXPECT_EQ(TaskId::Parse("train/food_extra/11").ToString(), "train/food_extra/11");
  const Task& t = Bundled().Find(id);
  EXPECT_EQ(t.id, id);
  EXPECT_EQ(&t, &Bundled().Find(Split::kTest, "animal").tasks[4]);
}

TEST(TaskIdTest, OrdersBySplitThenCategoryThenIndex) {
  EXPECT_LT(TaskId::Parse("train/zzz/11"), TaskId::Parse("test/aaa/0"));
  EXPECT_LT(TaskId::Parse("test/animal/4"), TaskId::Parse("test/country/0"));
  EXPECT_LT(TaskId::Parse("test/animal/4"), TaskId::Parse("test/animal/10"));
  EXPECT_FALSE(TaskId::Parse("test/animal/4") < TaskId::Parse("test/animal/4"));
}

TEST(TaskIdTest, BadTextNamesTextAndValidForm) {
  for (const std::string text :
       {"test/animal", "dev/animal/4", "test/animal/12", "test/animal/x", "test//3",
        "test/animal/04", "test/Animal/4", "test/animal/4/", "test/animal/-1", ""}) {
    try {
      TaskId::Parse(text);
      ADD_FAILURE() << "accepted '" << text << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(),
                  AllOf(HasSubstr("task id '" + text + "'"),
                        HasSubstr("valid: split/category/index"), HasSubstr("e.g. test/animal/4")));
    }
  }
}

TEST(SplitTest, NamesAndParse) {
  EXPECT_STREQ(SplitName(Split::kTrain), "train");
  EXPECT_STREQ(SplitName(Split::kTest), "test");
  EXPECT_EQ(ParseSplit("test"), Split::kTest);
  try {
    ParseSplit("valid");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("split 'valid'"), HasSubstr("valid: train, test")));
  }
}

TEST(MakeInstructionTest, PrefixesTheWhereMissing) {
  EXPECT_EQ(MakeInstruction("the red cube", "the image of a giraffe"),
            "Pick up the red cube and place it onto the image of a giraffe.");
  EXPECT_EQ(MakeInstruction("leftmost cube", "flag of France"),
            "Pick up the leftmost cube and place it onto the flag of France.");
  // Only the exact word "the " counts; capitalisation is kept.
  EXPECT_EQ(MakeInstruction("theatre-coloured cube", "Mount Fuji"),
            "Pick up the theatre-coloured cube and place it onto the Mount Fuji.");
}

TEST(CatalogFind, UnknownCategoryAndIndexListWhatIsValid) {
  try {
    Bundled().Find(Split::kTest, "animls");
    ADD_FAILURE();
  } catch (const std::out_of_range& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("unknown category 'animls'"), HasSubstr("split 'test'"),
                                HasSubstr("valid: country, number, animal, logo")));
  }
  try {
    Bundled().Find(TaskId{Split::kTrain, "animal", 12});
    ADD_FAILURE();
  } catch (const std::out_of_range& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("train/animal/12"), HasSubstr("valid: 0..11")));
  }
}

// ---------------------------------------------------------------- loader errors

TEST(LoadCatalogErrors, MissingFileAndBadJson) {
  try {
    LoadCatalog("/nonexistent/catalog.json");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("catalog: cannot open '/nonexistent/catalog.json'"));
  }
  const std::string path = ::testing::TempDir() + "/bad_catalog.json";
  std::ofstream(path) << "{\"schema_version\": 1,";
  try {
    LoadCatalog(path);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("catalog: " + path), HasSubstr("not valid JSON")));
  }
}

TEST(LoadCatalogErrors, SchemaVersion) {
  json j = BundledJson();
  j["schema_version"] = 2;
  EXPECT_THAT(ErrorOf(j), AllOf(HasSubstr("catalog: mutated.json: field 'schema_version'"),
                                HasSubstr("schema_version 2 is not supported; valid: 1")));
}

TEST(LoadCatalogErrors, UnknownKeyNamesPathAndValidKeys) {
  json j = BundledJson();
  j["categories"][2]["test"]["pictures"][1]["colour"] = "red";
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'animal', split 'test', picture 1, field 'colour'"),
                    HasSubstr("unknown key 'categories[2].test.pictures[1].colour'"),
                    HasSubstr("valid: keys id, source, literal, knowledge")));
  json top = BundledJson();
  top["version"] = 1;
  EXPECT_THAT(ErrorOf(top), AllOf(HasSubstr("unknown key 'version'"),
                                  HasSubstr("valid: keys schema_version, catalog_version, colours, "
                                            "positional_phrases, categories")));
}

TEST(LoadCatalogErrors, MissingField) {
  json j = BundledJson();
  j["categories"][2]["test"]["pictures"][1].erase("knowledge");
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'animal', split 'test', picture 1, field 'knowledge'"),
                    HasSubstr("missing field 'categories[2].test.pictures[1].knowledge'")));
  json t = BundledJson();
  t["categories"][4]["train"]["tasks"][7].erase("cube");
  EXPECT_THAT(ErrorOf(t), AllOf(HasSubstr("category 'fruit', split 'train', task 7, field 'cube'"),
                                HasSubstr("missing field")));
}

TEST(LoadCatalogErrors, WrongType) {
  json j = BundledJson();
  j["categories"][1]["train"]["tasks"][3]["picture"] = 7;
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'number', split 'train', task 3, field 'picture'"),
                    HasSubstr("expected a string, got number 7")));
}

TEST(LoadCatalogErrors, WrongCounts) {
  json tasks = BundledJson();
  tasks["categories"][2]["test"]["tasks"].erase(11);
  EXPECT_THAT(ErrorOf(tasks), AllOf(HasSubstr("category 'animal', split 'test', field 'tasks'"),
                                    HasSubstr("expected 12 entries, got 11"),
                                    HasSubstr("valid: exactly 12 tasks")));
  json pictures = BundledJson();
  pictures["categories"][3]["train"]["pictures"].push_back(
      pictures["categories"][3]["train"]["pictures"][0]);
  EXPECT_THAT(ErrorOf(pictures),
              AllOf(HasSubstr("category 'logo', split 'train', field 'pictures'"),
                    HasSubstr("expected 3 entries, got 4")));
  json cubes = BundledJson();
  cubes["categories"][0]["test"]["cubes"].erase(0);
  EXPECT_THAT(ErrorOf(cubes), AllOf(HasSubstr("category 'country', split 'test', field 'cubes'"),
                                    HasSubstr("expected 4 entries, got 3")));
  json categories = BundledJson();
  categories["categories"].erase(23);
  EXPECT_THAT(ErrorOf(categories),
              AllOf(HasSubstr("field 'categories'"), HasSubstr("expected 24 entries, got 23"),
                    HasSubstr("valid: exactly 24 categories: country, number")));
  json positional = BundledJson();
  positional["positional_phrases"]["test"][2].erase(0);
  EXPECT_THAT(ErrorOf(positional),
              AllOf(HasSubstr("split 'test', cube 2, field 'positional_phrases'"),
                    HasSubstr("expected 3 entries, got 2")));
}

TEST(LoadCatalogErrors, CategoryOrderAndDuplicates) {
  json j = BundledJson();
  std::swap(j["categories"][0], j["categories"][1]);
  EXPECT_THAT(ErrorOf(j), AllOf(HasSubstr("category 0, field 'name'"),
                                HasSubstr("category 0 is 'number', expected 'country'"),
                                HasSubstr("valid: country, number, animal")));
  json d = BundledJson();
  d["categories"][5]["name"] = "fruit";
  EXPECT_THAT(ErrorOf(d), AllOf(HasSubstr("category 5, field 'name'"),
                                HasSubstr("duplicate category name 'fruit'")));
}

TEST(LoadCatalogErrors, ColourTable) {
  json unknown = BundledJson();
  unknown["colours"]["pink"] = {1, 0.5, 0.5};
  EXPECT_THAT(ErrorOf(unknown),
              AllOf(HasSubstr("field 'colours.pink'"), HasSubstr("unknown colour 'pink'"),
                    HasSubstr("valid: red, green, blue, yellow, purple, orange, cyan, grey")));
  json rgb = BundledJson();
  rgb["colours"]["orange"] = {1, 0.5, 0};
  EXPECT_THAT(ErrorOf(rgb), AllOf(HasSubstr("field 'colours.orange'"),
                                  HasSubstr("rgb [1,0.5,0] is not the benchmark's orange"),
                                  HasSubstr("valid: [1, 0.549, 0]")));
  json missing = BundledJson();
  missing["colours"].erase("cyan");
  EXPECT_THAT(ErrorOf(missing), HasSubstr("missing colour 'cyan'"));
}

TEST(LoadCatalogErrors, UnknownCubeColourName) {
  json j = BundledJson();
  j["categories"][2]["train"]["cubes"][1] = "pink";
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'animal', split 'train', cube 1, field 'cubes'"),
                    HasSubstr("unknown colour 'pink'"),
                    HasSubstr("valid: red, green, blue, yellow, purple")));
}

TEST(LoadCatalogErrors, ColourPermutationRule) {
  json j = BundledJson();
  auto& cubes = j["categories"][5]["train"]["cubes"];  // permutation 5: red, yellow, blue, green
  std::swap(cubes[1], cubes[3]);
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'vegetable', split 'train', cube 1, field 'cubes'"),
                    HasSubstr("colour 'green' breaks the colour rule: expected [red, yellow, blue, "
                              "green], got [red, green, blue, yellow]"),
                    HasSubstr("valid: permutation 5 of [red, green, blue, yellow]")));
}

TEST(LoadCatalogErrors, PictureSourceKinds) {
  json none = BundledJson();
  none["categories"][2]["test"]["pictures"][0]["source"] = {{"emojii", "1F998"}};
  EXPECT_THAT(ErrorOf(none),
              AllOf(HasSubstr("category 'animal', split 'test', picture 0, field 'source'"),
                    HasSubstr("has no picture kind"),
                    HasSubstr("valid: exactly one of emoji, text, shape, flag, file")));
  json two = BundledJson();
  two["categories"][2]["test"]["pictures"][0]["source"]["text"] = "kangaroo";
  EXPECT_THAT(ErrorOf(two), AllOf(HasSubstr("picture 0, field 'source'"),
                                  HasSubstr("has 2 kinds (emoji, text)")));
}

TEST(LoadCatalogErrors, DuplicatePictureIdAndSource) {
  json id = BundledJson();
  id["categories"][17]["test"]["pictures"][2]["id"] = "giraffe";
  EXPECT_THAT(ErrorOf(id),
              AllOf(HasSubstr("category 'animal_extra', split 'test', picture 2, field 'id'"),
                    HasSubstr("picture id 'giraffe' is already used by category 'animal', split "
                              "'train', picture 0")));
  json src = BundledJson();
  src["categories"][17]["test"]["pictures"][2]["source"] = {{"emoji", "1F992"}};
  EXPECT_THAT(ErrorOf(src),
              AllOf(HasSubstr("category 'animal_extra', split 'test', picture 2, field 'source'"),
                    HasSubstr("is already used by category 'animal', split 'train', picture 0")));
  json bad = BundledJson();
  bad["categories"][2]["train"]["pictures"][0]["id"] = "Giraffe";
  EXPECT_THAT(ErrorOf(bad), AllOf(HasSubstr("picture id 'Giraffe' has the character 'G'"),
                                  HasSubstr("valid: lower-case letters, digits and '_'")));
}

TEST(LoadCatalogErrors, DuplicatedPhrasingInScene) {
  json j = BundledJson();
  auto& pics = j["categories"][2]["train"]["pictures"];
  pics[2]["knowledge"] = pics[0]["literal"];
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'animal', split 'train', picture 2, field 'knowledge'"),
                    HasSubstr("phrasing 'the image of a giraffe' duplicates picture 0 literal")));
  // Also when the copies differ only by the "the " that instructions add.
  json k = BundledJson();
  k["categories"][2]["train"]["pictures"][2]["knowledge"] = "image of a giraffe";
  EXPECT_THAT(ErrorOf(k), HasSubstr("duplicates picture 0 literal"));
}

TEST(LoadCatalogErrors, DuplicatedPositionalPhrase) {
  json j = BundledJson();
  j["positional_phrases"]["train"][3][2] = "the leftmost cube";
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("split 'train', cube 3, field 'positional_phrases'"),
                    HasSubstr("'the leftmost cube' is also listed for train cube slot 0")));
  json both = BundledJson();
  both["positional_phrases"]["test"][0][0] = "the leftmost cube";
  EXPECT_THAT(ErrorOf(both), AllOf(HasSubstr("split 'test', cube 0"),
                                   HasSubstr("is also listed for train cube slot 0")));
  json colour = BundledJson();
  colour["positional_phrases"]["test"][1][0] = "the cube next to the grey one";
  EXPECT_THAT(ErrorOf(colour), HasSubstr("names the colour 'grey'"));
}

TEST(LoadCatalogErrors, TestPositionalPhraseCopiedIntoTrain) {
  json j = BundledJson();
  const std::string test_phrase = j["positional_phrases"]["test"][0][0];
  j["categories"][2]["train"]["tasks"][1]["cube"] = test_phrase;  // task 1: cube slot 0
  EXPECT_THAT(ErrorOf(j), AllOf(HasSubstr("category 'animal', split 'train', task 1, field 'cube'"),
                                HasSubstr("'" + test_phrase +
                                          "' is a test positional phrase; a train scene "
                                          "may not use it")));
}

TEST(LoadCatalogErrors, TestPicturePhrasingCopiedIntoTrain) {
  json j = BundledJson();
  auto& train = j["categories"][0]["train"];
  const std::string old_literal = train["pictures"][0]["literal"];
  const std::string test_literal = j["categories"][5]["test"]["pictures"][0]["literal"];
  train["pictures"][0]["literal"] = test_literal;
  for (auto& t : train["tasks"]) {
    if (t["picture"] == old_literal) t["picture"] = test_literal;
  }
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'vegetable', split 'test', picture 0, field 'literal'"),
                    HasSubstr("'" + test_literal +
                              "' is also used in training (category "
                              "'country', split 'train', picture 0 literal)")));
}

TEST(LoadCatalogErrors, TaskPicturePhraseMustMatchItsPicture) {
  json j = BundledJson();
  j["categories"][2]["test"]["tasks"][4]["picture"] = "the giraffe";
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("catalog: mutated.json: category 'animal', split 'test', task 4, "
                              "field 'picture'"),
                    HasSubstr("'the giraffe' is neither phrasing of picture 1 ('the image of a "
                              "penguin', 'the flightless bird that huddles on Antarctic ice')"),
                    HasSubstr("valid: one of them")));
  json other = BundledJson();
  other["categories"][2]["test"]["tasks"][4]["picture"] =
      other["categories"][2]["test"]["pictures"][0]["literal"];
  EXPECT_THAT(ErrorOf(other), AllOf(HasSubstr("task 4, field 'picture'"),
                                    HasSubstr("it is the picture 0 literal")));
}

TEST(LoadCatalogErrors, TaskCubePhraseMustFitItsSlot) {
  // train/country: red, green, blue, yellow; task 0 is cube slot 0 (red).
  json colour = BundledJson();
  colour["categories"][0]["train"]["tasks"][0]["cube"] = "the green cube";
  EXPECT_THAT(ErrorOf(colour),
              AllOf(HasSubstr("category 'country', split 'train', task 0, field 'cube'"),
                    HasSubstr("'the green cube' names 'green', but cube slot 0 is 'red'"),
                    HasSubstr("valid: a colour phrase naming 'red'"),
                    HasSubstr("positional phrases for slot 0 ('the leftmost cube'")));
  json slot = BundledJson();
  slot["categories"][0]["train"]["tasks"][0]["cube"] = "the rightmost cube";
  EXPECT_THAT(ErrorOf(slot), HasSubstr("'the rightmost cube' is the positional phrase of cube "
                                       "slot 3, not of slot 0"));
  json neither = BundledJson();
  neither["categories"][0]["train"]["tasks"][0]["cube"] = "the cube";
  EXPECT_THAT(ErrorOf(neither), HasSubstr("names no colour and is no positional phrase"));
  json two = BundledJson();
  two["categories"][0]["train"]["tasks"][0]["cube"] = "the red cube, not the blue one";
  EXPECT_THAT(ErrorOf(two), HasSubstr("names 'red', 'blue', but cube slot 0 is 'red'"));
}

TEST(LoadCatalogErrors, TaskIndexMustBeItsPosition) {
  json j = BundledJson();
  j["categories"][6]["test"]["tasks"][9]["index"] = 10;
  EXPECT_THAT(ErrorOf(j), AllOf(HasSubstr("category 'food', split 'test', task 9, field 'index'"),
                                HasSubstr("index 10 at position 9"),
                                HasSubstr("valid: the task's position, 9")));
}

TEST(LoadCatalogErrors, SixAndSixBalance) {
  // A positional task of train/country rephrased by colour: 7 + 5.
  json j = BundledJson();
  auto& scene = j["categories"][0]["train"];
  const auto& c = Bundled().Find(Split::kTrain, "country");
  int changed = -1;
  for (int i = 0; i < kTasksPerScene && changed < 0; ++i) {
    if (!c.tasks[i].cube_by_colour) {
      scene["tasks"][i]["cube"] = "the shiny " + c.cubes[c.tasks[i].id.cube_slot()].name + " cube";
      changed = i;
    }
  }
  ASSERT_GE(changed, 0);
  EXPECT_THAT(ErrorOf(j), AllOf(HasSubstr("category 'country', split 'train', field 'tasks'"),
                                HasSubstr("7 tasks name the cube by colour and 5 by position"),
                                HasSubstr("valid: exactly 6 and 6")));
  // A knowledge task switched to its picture's literal phrasing: 7 + 5.
  json k = BundledJson();
  auto& ks = k["categories"][0]["train"];
  for (int i = 0; i < kTasksPerScene; ++i) {
    if (!c.tasks[i].picture_literal) {
      ks["tasks"][i]["picture"] = c.pictures[c.tasks[i].id.picture_slot()].literal;
      break;
    }
  }
  EXPECT_THAT(ErrorOf(k), AllOf(HasSubstr("category 'country', split 'train', field 'tasks'"),
                                HasSubstr("7 tasks use a literal picture phrase and 5 a "
                                          "world-knowledge one")));
}

TEST(LoadCatalogErrors, EmptyString) {
  json j = BundledJson();
  j["categories"][9]["test"]["pictures"][2]["literal"] = "";
  EXPECT_THAT(ErrorOf(j),
              AllOf(HasSubstr("category 'furniture', split 'test', picture 2, field 'literal'"),
                    HasSubstr("empty string")));
}

TEST(LoadCatalogErrors, ParsedBundledJsonEqualsLoadedFile) {
  const Catalog parsed = ParseCatalog(BundledJson(), "x.json");
  ASSERT_EQ(parsed.scenes.size(), Bundled().scenes.size());
  for (size_t i = 0; i < parsed.scenes.size(); ++i) {
    for (int t = 0; t < kTasksPerScene; ++t) {
      EXPECT_EQ(parsed.scenes[i].tasks[t].instruction, Bundled().scenes[i].tasks[t].instruction);
    }
  }
}

}  // namespace
}  // namespace wiser::tasks
