#include "tasks/asset_pack.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace wiser::tasks {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// An 8 x 8 white RGB PNG. The loader only checks that picture files exist,
// but the pack should look like a real one.
const std::string kPng(
    "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x08\x00\x00"
    "\x00\x08\x08\x02\x00\x00\x00\x4b\x6d\x29\xdc\x00\x00\x00\x0f\x49\x44\x41\x54\x78\xda\x63"
    "\xf8\x8f\x03\x30\x0c\x2d\x09\x00\xba\x1e\xbf\x41\x89\xe8\xb6\xbb\x00\x00\x00\x00\x49\x45"
    "\x4e\x44\xae\x42\x60\x82",
    72);

// Category 0 as the original configs write it: quoted scalars, block lists,
// table_images relative to images/ (and the two other accepted forms), a
// ref_exp.json beside the pictures. Line numbers matter to MalformedYaml.
const char* kPlanetConfig = R"(# A test pack in the original layout, written by asset_pack_test.
name: "planet"

train:
  cube_colors:
    - blue
    - red
    - yellow
    - green

  table_images:
    - path: "0_planet/train_saturn.jpg"
    - path: "images/0_planet/train_mars.png"
    - path: "elsewhere/train_earth.png"

  task_referring_expressions:
    - ["blue cube", "the picture of Saturn"]
    - ["the cube at the left end", "the fourth planet from the sun"]
    - ["blue cube", "the picture of Earth"]
    - ["the cube to the right of the blue cube", "the planet with bright rings"]
    - ["red cube", "the picture of Mars"]
    - ["the cube second from the left", "the planet we live on "]
    - ["yellow cube", "the picture of Saturn"]
    - ["the cube between the red and green cubes", "the fourth planet from the sun"]
    - ["yellow cube", "the picture of Earth"]
    - ["the cube at the right end", "the planet with bright rings"]
    - ["green cube", "the picture of Mars"]
    - ["the fourth cube from the left", "the planet we live on"]

test:
  cube_colors:
    - cyan
    - purple
    - grey
    - orange

  table_images:
    - path: "0_planet/test_venus.png"
    - path: "0_planet/test_jupiter.png"
    - path: "0_planet/test_neptune.png"

  task_referring_expressions:
    - ["cyan cube", "the picture of Venus"]
    - ["the cube at the left end", "the largest planet"]
    - ["cyan cube", "the picture of Neptune"]
    - ["the cube right of the cyan cube", "the hottest planet"]
    - ["purple cube", "the picture of Jupiter"]
    - ["the cube second from the left", "the planet farthest from the sun"]
    - ["grey cube", "the picture of Venus"]
    - ["the cube left of the orange cube", "the largest planet"]
    - ["grey cube", "the picture of Neptune"]
    - ["the cube at the right end", "the hottest planet"]
    - ["orange cube", "the picture of Jupiter"]
    - ["the cube right of the grey cube", "the planet farthest from the sun"]
)";

// Keys: a stem, a file name, the object form; one entry names no picture.
const char* kPlanetRefExp = R"({
  "train_saturn": ["the picture of Saturn", "the planet with bright rings"],
  "train_mars.png": ["the picture of Mars", "the fourth planet from the sun"],
  "train_earth": {"literal": "the picture of Earth", "knowledge": "the planet we live on"},
  "test_venus": ["the picture of Venus", "the hottest planet"],
  "test_jupiter": ["the picture of Jupiter", "the largest planet"],
  "test_neptune": ["the picture of Neptune", "the planet farthest from the sun"],
  "train_pluto": ["the picture of Pluto", "the dwarf planet"]
})";

// Category 1: flow style, unquoted, no table_images (the pictures are the
// sorted train_* / test_* files), no ref_exp.json, one colour as RGB.
const char* kDigitName = "name: digit\n";
const char* kDigitTrain = R"(train:
  cube_colors: [green, yellow, red, blue]
  task_referring_expressions:
    - [green cube, the picture of ten]
    - [the cube at the left end, the number after eight]
    - [green cube, the picture of the letter b]
    - [the cube right of the green cube, the number of fingers on two hands]
    - [yellow cube, the picture of nine]
    - [the cube second from the left, the second letter of the alphabet]
    - [red cube, the picture of ten]
    - [the cube between the yellow and blue cubes, the number after eight]
    - [red cube, the picture of the letter b]
    - [the cube at the right end, the number of fingers on two hands]
    - [blue cube, the picture of nine]
    - [the fourth cube from the left, the second letter of the alphabet]
)";
const char* kDigitTest = R"(test:
  cube_colors: [orange, [0.157, 0.157, 0.157], purple, cyan]
  task_referring_expressions:
    - [orange cube, the picture of a capital Z]
    - [the cube at the left end, the first letter]
    - [orange cube, the picture of a small b]
    - [the cube right of the orange cube, the last letter]
    - [grey cube, the picture of a small a]
    - [the cube second from the left, the letter after a]
    - [purple cube, the picture of a capital Z]
    - [the cube between the grey and cyan cubes, the first letter]
    - [purple cube, the picture of a small b]
    - [the cube at the right end, the last letter]
    - [cyan cube, the picture of a small a]
    - [the fourth cube from the left, the letter after a]
)";

class AssetPackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("wiser-asset-pack-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    Write("configs/config_0.yaml", kPlanetConfig);
    Write("configs/config_1.yaml", std::string(kDigitName) + kDigitTrain + kDigitTest);
    Write("configs/generate_configs.py", "# not a config\n");
    // The original stores JPEGs too; the loader does not decode pictures.
    for (const char* name : {"train_saturn.jpg", "train_mars.png", "train_earth.png",
                             "test_venus.png", "test_jupiter.png", "test_neptune.png"}) {
      Write(std::string("images/0_planet/") + name, kPng);
    }
    Write("images/0_planet/ref_exp.json", kPlanetRefExp);
    // Created out of sorted order; sorted: train_10, train_9, train_b and
    // test_Z, test_a, test_b. The others are not pictures of a split.
    for (const char* name : {"train_b.png", "train_9.png", "train_10.png", "test_b.png",
                             "test_Z.png", "test_a.png", "train_notes.txt", "other_train_x.png"}) {
      Write(std::string("images/1_digit/") + name, kPng);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Write(const std::string& rel, const std::string& bytes) {
    const fs::path path = dir_ / rel;
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << bytes;
  }
  std::string Read(const std::string& rel) {
    std::ifstream in(dir_ / rel, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  // Replaces the one occurrence of `from` in file `rel`.
  void Edit(const std::string& rel, const std::string& from, const std::string& to) {
    std::string text = Read(rel);
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    ASSERT_EQ(text.find(from, at + 1), std::string::npos) << "not unique: " << from;
    text.replace(at, from.size(), to);
    Write(rel, text);
  }
  Catalog Load() { return LoadAssetPack(dir_.string()); }
  // The message LoadAssetPack throws; a test failure if it does not throw.
  std::string Error() {
    try {
      LoadAssetPack(dir_.string());
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "LoadAssetPack did not throw";
    return "";
  }
  std::string Abs(const std::string& rel) { return fs::absolute(dir_ / rel).lexically_normal(); }

  fs::path dir_;
};

TEST_F(AssetPackTest, LoadsTwoScenesPerCategoryInIndexOrder) {
  const Catalog c = Load();
  EXPECT_EQ(c.source, dir_.string());
  ASSERT_EQ(c.scenes.size(), 4u);
  const char* categories[] = {"planet", "planet", "digit", "digit"};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(c.scenes[k].category, categories[k]);
    EXPECT_EQ(c.scenes[k].category_index, k / 2);
    EXPECT_EQ(c.scenes[k].split, k % 2 == 0 ? Split::kTrain : Split::kTest);
  }
}

TEST_F(AssetPackTest, AcceptsAnySubsetOfCategories) {
  fs::remove(dir_ / "configs/config_0.yaml");
  Write("configs/config_7.yaml", std::string(kPlanetConfig));
  fs::rename(dir_ / "images/0_planet", dir_ / "images/7_planet");
  Edit("configs/config_7.yaml", "    - path: \"0_planet/test_venus.png\"",
       "    - path: \"7_planet/test_venus.png\"");
  Edit("configs/config_7.yaml", "    - path: \"0_planet/test_jupiter.png\"",
       "    - path: \"7_planet/test_jupiter.png\"");
  Edit("configs/config_7.yaml", "    - path: \"0_planet/test_neptune.png\"",
       "    - path: \"7_planet/test_neptune.png\"");
  Edit("configs/config_7.yaml", "0_planet/train_saturn.jpg", "7_planet/train_saturn.jpg");
  Edit("configs/config_7.yaml", "images/0_planet/train_mars.png", "images/7_planet/train_mars.png");
  const Catalog c = Load();
  ASSERT_EQ(c.scenes.size(), 4u);
  EXPECT_EQ(c.scenes[0].category, "digit");
  EXPECT_EQ(c.scenes[0].category_index, 1);
  EXPECT_EQ(c.scenes[2].category, "planet");
  EXPECT_EQ(c.scenes[2].category_index, 7);
  EXPECT_EQ(c.scenes[2].pictures[0].literal, "the picture of Saturn");
}

TEST_F(AssetPackTest, CubeColoursAreNamedInSlotOrderWithTheOriginalRgb) {
  const Catalog c = Load();
  const char* names[4][4] = {{"blue", "red", "yellow", "green"},
                             {"cyan", "purple", "grey", "orange"},
                             {"green", "yellow", "red", "blue"},
                             {"orange", "grey", "purple", "cyan"}};
  for (int s = 0; s < 4; ++s) {
    for (int k = 0; k < 4; ++k) EXPECT_EQ(c.scenes[s].cubes[k].name, names[s][k]) << s << k;
  }
  EXPECT_EQ(c.scenes[0].cubes[1].rgb, Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(c.scenes[1].cubes[1].rgb, Eigen::Vector3f(0.706f, 0, 1));
  EXPECT_EQ(c.scenes[1].cubes[3].rgb, Eigen::Vector3f(1, 0.549f, 0));
  // [0.157, 0.157, 0.157] is the palette's grey, so it is named grey.
  EXPECT_EQ(c.scenes[3].cubes[1].rgb, Eigen::Vector3f(0.157f, 0.157f, 0.157f));
}

TEST_F(AssetPackTest, ColourNamesAreCaseInsensitiveAndOtherRgbIsNamedByValue) {
  Edit("configs/config_1.yaml", "[green, yellow, red, blue]",
       "[Green, YELLOW, [0.5, 0.25, 1], blue]");
  const Catalog c = Load();
  EXPECT_EQ(c.scenes[2].cubes[0].name, "green");
  EXPECT_EQ(c.scenes[2].cubes[1].name, "yellow");
  EXPECT_EQ(c.scenes[2].cubes[2].name, "rgb(0.500,0.250,1.000)");
  EXPECT_EQ(c.scenes[2].cubes[2].rgb, Eigen::Vector3f(0.5f, 0.25f, 1.0f));
  // "red cube" no longer names the cube in slot 2 by its colour.
  EXPECT_FALSE(c.scenes[2].tasks[6].cube_by_colour);
}

TEST_F(AssetPackTest, TableImagesDefineThePicturesInTheirOrder) {
  const Catalog c = Load();
  const Scene& train = c.scenes[0];
  // Not sorted order (earth, mars, saturn): the config's order.
  EXPECT_EQ(train.pictures[0].id, "planet/train/train_saturn");
  EXPECT_EQ(train.pictures[1].id, "planet/train/train_mars");
  EXPECT_EQ(train.pictures[2].id, "planet/train/train_earth");
  // Relative to images/, to the pack, and by file name in the category folder.
  EXPECT_EQ(train.pictures[0].source,
            (nlohmann::json{{"file", Abs("images/0_planet/train_saturn.jpg")}}));
  EXPECT_EQ(train.pictures[1].source,
            (nlohmann::json{{"file", Abs("images/0_planet/train_mars.png")}}));
  EXPECT_EQ(train.pictures[2].source,
            (nlohmann::json{{"file", Abs("images/0_planet/train_earth.png")}}));
  EXPECT_EQ(c.scenes[1].pictures[1].id, "planet/test/test_jupiter");
  EXPECT_TRUE(fs::path(train.pictures[0].source["file"].get<std::string>()).is_absolute());
}

TEST_F(AssetPackTest, WithoutTableImagesThePicturesArePlainSortedFileNames) {
  const Catalog c = Load();
  EXPECT_EQ(c.scenes[2].pictures[0].id, "digit/train/train_10");
  EXPECT_EQ(c.scenes[2].pictures[1].id, "digit/train/train_9");
  EXPECT_EQ(c.scenes[2].pictures[2].id, "digit/train/train_b");
  EXPECT_EQ(c.scenes[3].pictures[0].id, "digit/test/test_Z");
  EXPECT_EQ(c.scenes[3].pictures[1].id, "digit/test/test_a");
  EXPECT_EQ(c.scenes[3].pictures[2].id, "digit/test/test_b");
  EXPECT_EQ(c.scenes[2].pictures[0].source,
            (nlohmann::json{{"file", Abs("images/1_digit/train_10.png")}}));
}

TEST_F(AssetPackTest, PhrasingsComeFromRefExpJsonByStemFileNameOrObject) {
  const Catalog c = Load();
  const Scene& train = c.scenes[0];
  EXPECT_EQ(train.pictures[0].literal, "the picture of Saturn");
  EXPECT_EQ(train.pictures[0].knowledge, "the planet with bright rings");
  EXPECT_EQ(train.pictures[1].literal, "the picture of Mars");
  EXPECT_EQ(train.pictures[1].knowledge, "the fourth planet from the sun");
  EXPECT_EQ(train.pictures[2].literal, "the picture of Earth");
  EXPECT_EQ(train.pictures[2].knowledge, "the planet we live on");
  EXPECT_EQ(c.scenes[1].pictures[2].knowledge, "the planet farthest from the sun");
  // So picture_literal is semantic here: task 1 uses Mars' knowledge phrasing.
  EXPECT_FALSE(train.tasks[1].picture_literal);
  EXPECT_TRUE(train.tasks[4].picture_literal);
}

TEST_F(AssetPackTest, WithoutRefExpThePhrasingsArePositional) {
  const Catalog c = Load();
  const Scene& train = c.scenes[2];
  // Slot 0 (tasks 0, 3, 6, 9): first distinct phrase, then the second.
  EXPECT_EQ(train.pictures[0].literal, "the picture of ten");
  EXPECT_EQ(train.pictures[0].knowledge, "the number of fingers on two hands");
  // Slot 1 (tasks 1, 4, 7, 10) starts with the knowledge-style phrase, which
  // therefore becomes "literal": the flag is positional only.
  EXPECT_EQ(train.pictures[1].literal, "the number after eight");
  EXPECT_EQ(train.pictures[1].knowledge, "the picture of nine");
  EXPECT_TRUE(train.tasks[1].picture_literal);
  EXPECT_FALSE(train.tasks[4].picture_literal);
}

TEST_F(AssetPackTest, TasksCarryIdsPhrasesFlagsAndInstructions) {
  const Catalog c = Load();
  const Scene& train = c.scenes[0];
  for (int t = 0; t < kTasksPerScene; ++t) {
    EXPECT_EQ(train.tasks[t].id, (TaskId{Split::kTrain, "planet", t}));
  }
  const Task& t4 = train.tasks[4];
  EXPECT_EQ(t4.id.ToString(), "train/planet/4");
  EXPECT_EQ(t4.cube_phrase, "red cube");
  EXPECT_EQ(t4.picture_phrase, "the picture of Mars");
  EXPECT_TRUE(t4.cube_by_colour);
  EXPECT_TRUE(t4.picture_literal);
  EXPECT_EQ(t4.instruction, "Pick up the red cube and place it onto the picture of Mars.");
  // Names the blue cube, but the target (slot 1) is red: positional.
  const Task& t3 = train.tasks[3];
  EXPECT_EQ(t3.cube_phrase, "the cube to the right of the blue cube");
  EXPECT_FALSE(t3.cube_by_colour);
  EXPECT_FALSE(t3.picture_literal);
  EXPECT_EQ(t3.instruction,
            "Pick up the cube to the right of the blue cube and place it onto the planet with "
            "bright rings.");
  // The trailing space of "the planet we live on " is trimmed.
  EXPECT_EQ(train.tasks[5].picture_phrase, "the planet we live on");
  int by_colour = 0;
  for (const Task& t : train.tasks) by_colour += t.cube_by_colour ? 1 : 0;
  EXPECT_EQ(by_colour, 6);
  EXPECT_EQ(c.scenes[3].tasks[4].id.ToString(), "test/digit/4");
  EXPECT_TRUE(c.scenes[3].tasks[4].cube_by_colour);  // "grey cube", from the RGB triple
}

TEST_F(AssetPackTest, ColourMatchIsAWholeWordIgnoringCase) {
  Edit("configs/config_0.yaml", "[\"red cube\", \"the picture of Mars\"]",
       "[\"the Red cube\", \"the picture of Mars\"]");
  Edit("configs/config_0.yaml", "[\"green cube\", \"the picture of Mars\"]",
       "[\"the greenish cube\", \"the picture of Mars\"]");
  const Catalog c = Load();
  EXPECT_TRUE(c.scenes[0].tasks[4].cube_by_colour);
  EXPECT_FALSE(c.scenes[0].tasks[10].cube_by_colour);
  EXPECT_EQ(c.scenes[0].tasks[4].instruction,
            "Pick up the Red cube and place it onto the picture of Mars.");
}

TEST_F(AssetPackTest, VersionTellsPacksApart) {
  const std::string v = Load().version;
  ASSERT_EQ(v.size(), std::string("asset-pack:").size() + 16);
  EXPECT_EQ(v.rfind("asset-pack:", 0), 0u);
  EXPECT_EQ(v.find_first_not_of("0123456789abcdef", 11), std::string::npos) << v;
  EXPECT_EQ(Load().version, v);

  // A copy elsewhere is the same pack.
  const fs::path copy = dir_.string() + "-copy";
  fs::remove_all(copy);
  fs::copy(dir_, copy, fs::copy_options::recursive);
  EXPECT_EQ(LoadAssetPack(copy.string()).version, v);
  fs::remove_all(copy);

  // Any change to a config's bytes, even a comment, is another pack.
  const std::string yaml = Read("configs/config_1.yaml");
  Write("configs/config_1.yaml", yaml + "# edited\n");
  const std::string edited = Load().version;
  EXPECT_NE(edited, v);
  Write("configs/config_1.yaml", yaml);
  EXPECT_EQ(Load().version, v);

  // So is a renamed picture (sorted order unchanged), and a changed ref_exp.json.
  fs::rename(dir_ / "images/1_digit/train_b.png", dir_ / "images/1_digit/train_c.png");
  EXPECT_NE(Load().version, v);
  fs::rename(dir_ / "images/1_digit/train_c.png", dir_ / "images/1_digit/train_b.png");
  Edit("images/0_planet/ref_exp.json", "the dwarf planet", "a dwarf planet");
  EXPECT_NE(Load().version, v);
}

// --- Errors: each names the file, where in it, the bad value and what is valid.

TEST_F(AssetPackTest, MissingFolderIsAnError) {
  const std::string missing = dir_.string() + "/nope";
  try {
    LoadAssetPack(missing);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + missing + "' does not exist"));
    EXPECT_THAT(e.what(), HasSubstr("valid: a folder holding configs/config_{i}.yaml"));
  }
}

TEST_F(AssetPackTest, FolderWithoutConfigsIsAnError) {
  fs::remove_all(dir_ / "configs");
  EXPECT_THAT(Error(), HasSubstr("has no configs/ folder (" + (dir_ / "configs").string() + ")"));
}

TEST_F(AssetPackTest, FolderWithoutImagesIsAnError) {
  fs::remove_all(dir_ / "images");
  EXPECT_THAT(Error(), HasSubstr("has no images/ folder (" + (dir_ / "images").string() + ")"));
}

TEST_F(AssetPackTest, ConfigsWithoutAnyConfigFileIsAnError) {
  fs::remove(dir_ / "configs/config_0.yaml");
  fs::remove(dir_ / "configs/config_1.yaml");
  EXPECT_THAT(Error(), HasSubstr("holds no config_{i}.yaml"));
}

TEST_F(AssetPackTest, ConfigIndexOutsideTheCategoriesIsAnError) {
  Write("configs/config_24.yaml", kPlanetConfig);
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr((dir_ / "configs/config_24.yaml").string()));
  EXPECT_THAT(e, HasSubstr("config index '24' is not a category index; valid: config_0.yaml .. "
                           "config_23.yaml"));
}

TEST_F(AssetPackTest, MalformedYamlNamesTheFileAndLine) {
  // Line 6 of config_0 is "    - blue"; a less indented key on line 7 breaks the list.
  Edit("configs/config_0.yaml", "    - blue\n", "    - blue\n   oops: 1\n");
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr((dir_ / "configs/config_0.yaml").string()));
  EXPECT_THAT(e, HasSubstr("category (config 0): not valid YAML: line 7, column 4: "));
}

TEST_F(AssetPackTest, MissingNameIsAnError) {
  Write("configs/config_1.yaml", std::string(kDigitTrain) + kDigitTest);
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr((dir_ / "configs/config_1.yaml").string()));
  EXPECT_THAT(e, HasSubstr("category (config 1), field 'name': is missing"));
}

TEST_F(AssetPackTest, RepeatedCategoryNameIsAnError) {
  Edit("configs/config_1.yaml", "name: digit", "name: planet");
  EXPECT_THAT(Error(), HasSubstr("field 'name': 'planet' is also the name of config 0"));
}

TEST_F(AssetPackTest, MissingSplitIsAnError) {
  Write("configs/config_1.yaml", std::string(kDigitName) + kDigitTrain);
  EXPECT_THAT(Error(), HasSubstr("config_1.yaml: category 'digit' (config 1), split 'test': "
                                 "section is missing; valid: both a train: and a test: mapping"));
}

TEST_F(AssetPackTest, UnknownKeyIsAnErrorListingTheValidKeys) {
  Edit("configs/config_1.yaml", "  cube_colors: [green", "  cube_colours: [green");
  EXPECT_THAT(Error(), HasSubstr("category 'digit' (config 1), split 'train', field "
                                 "'cube_colours': unknown key 'cube_colours'; valid: cube_colors, "
                                 "table_images, task_referring_expressions"));
}

TEST_F(AssetPackTest, WrongNumberOfColoursNamesCategorySplitAndField) {
  Edit("configs/config_1.yaml", "[green, yellow, red, blue]", "[green, yellow, red]");
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr((dir_ / "configs/config_1.yaml").string()));
  EXPECT_THAT(e, HasSubstr("category 'digit' (config 1), split 'train', field 'cube_colors': has 3 "
                           "entries; valid: 4 distinct colours, each one of red, green, blue, "
                           "yellow, purple, orange, cyan, grey"));
}

TEST_F(AssetPackTest, MissingColoursIsAnError) {
  Edit("configs/config_1.yaml", "  cube_colors: [orange, [0.157, 0.157, 0.157], purple, cyan]\n",
       "");
  EXPECT_THAT(Error(),
              HasSubstr("split 'test', field 'cube_colors': is missing; valid: 4 distinct"));
}

TEST_F(AssetPackTest, UnknownColourIsAnError) {
  Edit("configs/config_0.yaml", "    - grey\n", "    - pink\n");
  EXPECT_THAT(Error(), HasSubstr("category 'planet' (config 0), split 'test', field "
                                 "'cube_colors[2]': unknown colour 'pink'; valid: 4 distinct"));
}

TEST_F(AssetPackTest, RepeatedColourIsAnError) {
  Edit("configs/config_1.yaml", "[green, yellow, red, blue]", "[green, yellow, green, blue]");
  EXPECT_THAT(Error(), HasSubstr("field 'cube_colors': colour 'green' appears at slots 0 and 2"));
}

TEST_F(AssetPackTest, RgbOutsideZeroToOneIsAnError) {
  Edit("configs/config_1.yaml", "[0.157, 0.157, 0.157]", "[0.157, 1.5, 0.157]");
  EXPECT_THAT(Error(), HasSubstr("split 'test', field 'cube_colors[1]': component 1 '1.5' is not a "
                                 "number in [0, 1]"));
}

TEST_F(AssetPackTest, TableImagesNotThreeIsAnError) {
  Edit("configs/config_0.yaml", "    - path: \"0_planet/test_neptune.png\"\n", "");
  EXPECT_THAT(Error(), HasSubstr("category 'planet' (config 0), split 'test', field "
                                 "'table_images': has 2 entries; valid: 3 entries {path: P}"));
}

TEST_F(AssetPackTest, TableImageWithoutPathIsAnError) {
  Edit("configs/config_0.yaml", "    - path: \"0_planet/test_jupiter.png\"",
       "    - file: \"0_planet/test_jupiter.png\"");
  EXPECT_THAT(Error(),
              HasSubstr("split 'test', field 'table_images[1].path': is missing; valid: an "
                        "entry {path: P}"));
}

TEST_F(AssetPackTest, MissingPictureFileNamesItsPath) {
  fs::remove(dir_ / "images/0_planet/train_mars.png");
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr("category 'planet' (config 0), split 'train', field "
                           "'table_images[1].path': picture file "
                           "'images/0_planet/train_mars.png' does not exist; tried: "));
  EXPECT_THAT(e, HasSubstr((dir_ / "images/0_planet/train_mars.png").string()));
  EXPECT_THAT(e, HasSubstr((dir_ / "images/images/0_planet/train_mars.png").string()));
}

TEST_F(AssetPackTest, SamePictureTwiceInASceneIsAnError) {
  Edit("configs/config_0.yaml", "    - path: \"0_planet/test_jupiter.png\"",
       "    - path: \"0_planet/test_venus.png\"");
  EXPECT_THAT(Error(), HasSubstr("field 'table_images': slots 0 and 1 are the same picture"));
}

TEST_F(AssetPackTest, CategoryFolderWithoutThreePicturesIsAnError) {
  fs::remove(dir_ / "images/1_digit/train_9.png");
  EXPECT_THAT(Error(), HasSubstr("split 'train', field 'table_images': is absent and " +
                                 (dir_ / "images/1_digit").string() +
                                 " holds 2 train_* pictures (train_10.png, train_b.png); valid: "
                                 "exactly 3"));
}

TEST_F(AssetPackTest, CategoryFolderMissingIsAnErrorWhenItIsNeeded) {
  fs::remove_all(dir_ / "images/1_digit");
  EXPECT_THAT(Error(), HasSubstr("field 'table_images': is absent and the images folder " +
                                 (dir_ / "images/1_digit").string() + " does not exist"));
}

TEST_F(AssetPackTest, WrongNumberOfReferringExpressionsIsAnError) {
  Edit("configs/config_1.yaml", "    - [the fourth cube from the left, the letter after a]\n", "");
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr((dir_ / "configs/config_1.yaml").string()));
  EXPECT_THAT(e, HasSubstr("category 'digit' (config 1), split 'test', field "
                           "'task_referring_expressions': has 11 entries; valid: 12 [cube phrase, "
                           "picture phrase] pairs"));
}

TEST_F(AssetPackTest, ReferringExpressionThatIsNotAPairIsAnError) {
  Edit("configs/config_1.yaml", "    - [yellow cube, the picture of nine]",
       "    - [yellow cube, the picture of nine, the number nine]");
  EXPECT_THAT(Error(), HasSubstr("split 'train', task 4, field 'task_referring_expressions[4]': is "
                                 "not a pair of 2 strings; valid: [cube phrase, picture phrase]"));
}

TEST_F(AssetPackTest, EmptyPhraseIsAnError) {
  Edit("configs/config_0.yaml", "[\"red cube\", \"the picture of Mars\"]",
       "[\"red cube\", \"  \"]");
  EXPECT_THAT(Error(), HasSubstr("split 'train', task 4, field 'task_referring_expressions[4][1]': "
                                 "is empty; valid: a picture phrase"));
}

TEST_F(AssetPackTest, MalformedRefExpJsonIsAnError) {
  Write("images/0_planet/ref_exp.json", "{\"train_saturn\": [\"the picture of Saturn\",");
  const std::string e = Error();
  EXPECT_THAT(e, HasSubstr("asset pack: " + (dir_ / "images/0_planet/ref_exp.json").string() +
                           ": category 'planet' (config 0): malformed JSON: "));
}

TEST_F(AssetPackTest, RefExpEntryOfTheWrongShapeIsAnError) {
  Edit("images/0_planet/ref_exp.json", "[\"the picture of Pluto\", \"the dwarf planet\"]",
       "\"the dwarf planet\"");
  EXPECT_THAT(Error(), HasSubstr("ref_exp.json: category 'planet' (config 0), field 'train_pluto': "
                                 "is \"the dwarf planet\"; valid: an object mapping"));
}

}  // namespace
}  // namespace wiser::tasks
