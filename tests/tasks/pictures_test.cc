#include "tasks/pictures.h"

#include <array>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/digest.h"
#include "tasks/picture_shapes.h"

namespace wiser::tasks {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

constexpr int kSize = 256;
using Rgb = std::array<int, 3>;
constexpr Rgb kWhite{255, 255, 255};

Rgb At(const scenes::ImageRgb8& image, int x, int y) {
  const size_t i = (static_cast<size_t>(y) * image.width + x) * 3;
  return {image.data[i], image.data[i + 1], image.data[i + 2]};
}

Rgb Hex(unsigned rgb) {
  return {static_cast<int>(rgb >> 16), static_cast<int>((rgb >> 8) & 0xFF),
          static_cast<int>(rgb & 0xFF)};
}

bool IsWhite(const Rgb& p) { return p == kWhite; }

// The bounding box of all non-white pixels: {x0, y0, x1, y1}, inclusive.
std::array<int, 4> InkBox(const scenes::ImageRgb8& image) {
  std::array<int, 4> box{image.width, image.height, -1, -1};
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (IsWhite(At(image, x, y))) continue;
      box = {std::min(box[0], x), std::min(box[1], y), std::max(box[2], x), std::max(box[3], y)};
    }
  }
  return box;
}

// Mean x of the ink (channel sum < 600) in rows [y0, y1].
double MeanInkX(const scenes::ImageRgb8& image, int y0, int y1, int* count = nullptr) {
  double sum = 0;
  int n = 0;
  for (int y = y0; y <= y1; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const Rgb p = At(image, x, y);
      if (p[0] + p[1] + p[2] < 600) sum += x, ++n;
    }
  }
  if (count != nullptr) *count = n;
  return n > 0 ? sum / n : -1;
}

int CountPixels(const scenes::ImageRgb8& image, const Rgb& color) {
  int n = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) n += At(image, x, y) == color;
  }
  return n;
}

int CountNonWhite(const scenes::ImageRgb8& image) {
  return image.width * image.height - CountPixels(image, kWhite);
}

void ExpectWhiteCorners(const scenes::ImageRgb8& image) {
  const int e = image.width - 1;
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{0, 0}, {e, 0}, {0, e}, {e, e}}) {
    EXPECT_EQ(At(image, x, y), kWhite) << "corner " << x << "," << y;
  }
}

// The message of the E that f throws (a test failure if it throws none).
template <typename E, typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return "";
}

std::string InvalidArgument(const json& source, int size_px = 64) {
  return ErrorOf<std::invalid_argument>([&] { RenderPicture(source, size_px); });
}

// A fresh folder for this test (tests may run in parallel processes).
fs::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir =
      fs::path(::testing::TempDir()) /
      ("wiser_pictures_" + std::string(info->test_suite_name()) + "_" + info->name());
  fs::remove_all(dir);
  return dir;
}

const std::vector<std::string> kShapes = {
    "circle", "square",   "triangle", "star", "hexagon",    "pentagon", "diamond",   "heart",
    "cross",  "crescent", "arrow",    "ring", "semicircle", "octagon",  "rectangle", "oval"};

json FrenchFlag() {
  return json::parse(
      R"({"flag": {"stripes": ["#0055A4", "#FFFFFF", "#EF4135"], "direction": "vertical"}})");
}

// Flag geometry at kSize: 86 % of 256 = 220 px wide, 147 px high, centred.
constexpr int kFlagW = 220, kFlagH = 147;
constexpr int kFlagX0 = (kSize - kFlagW) / 2, kFlagY0 = (kSize - kFlagH) / 2;

// ---- Determinism, sizes, threads --------------------------------------------------------

std::vector<json> OneOfEachKind() {
  return {json{{"emoji", "1F992"}},
          json{{"emoji", "1F1EB 1F1F7"}},
          json{{"text", "7"}},
          json{{"text", "CAT\n3+4"}, {"color", "#2060D0"}},
          json{{"shape", "star"}, {"color", "#D02020"}},
          json{{"shape", "heart"}, {"color", "#D02020"}, {"outline", true}},
          FrenchFlag(),
          json::parse(R"({"flag": {"stripes": ["#FFFFFF"], "disc": "#BC002D"}})")};
}

TEST(RenderPicture, IsDeterministicAndSquare) {
  for (const json& source : OneOfEachKind()) {
    const scenes::ImageRgb8 a = RenderPicture(source, kSize);
    const scenes::ImageRgb8 b = RenderPicture(source, kSize);
    EXPECT_EQ(a.width, kSize) << source;
    EXPECT_EQ(a.height, kSize) << source;
    ASSERT_EQ(a.data.size(), size_t{kSize} * kSize * 3) << source;
    EXPECT_TRUE(a == b) << source;
    ExpectWhiteCorners(a);
  }
}

TEST(RenderPicture, ThreadsRenderTheSameBytes) {
  const std::vector<json> sources = OneOfEachKind();
  std::vector<scenes::ImageRgb8> serial;
  for (const json& s : sources) serial.push_back(RenderPicture(s, 128));
  std::vector<std::vector<scenes::ImageRgb8>> parallel(4);
  std::vector<std::thread> threads;
  for (auto& out : parallel) {
    threads.emplace_back([&sources, &out] {
      for (const json& s : sources) out.push_back(RenderPicture(s, 128));
    });
  }
  for (std::thread& t : threads) t.join();
  for (const auto& out : parallel) {
    ASSERT_EQ(out.size(), serial.size());
    for (size_t i = 0; i < out.size(); ++i) EXPECT_TRUE(out[i] == serial[i]) << sources[i];
  }
}

TEST(RenderPicture, RendersEveryKindAtTheSmallestAndAnOddSize) {
  for (const int size : {16, 333}) {
    for (const json& source : OneOfEachKind()) {
      const scenes::ImageRgb8 image = RenderPicture(source, size);
      EXPECT_EQ(image.width, size) << source;
      EXPECT_EQ(image.height, size) << source;
      EXPECT_GT(CountNonWhite(image), 0) << source << " at " << size;
      ExpectWhiteCorners(image);
    }
  }
}

TEST(RenderPicture, SizeOutOfRangeIsRejected) {
  const json source = {{"shape", "circle"}};
  EXPECT_THAT(InvalidArgument(source, 15),
              HasSubstr("picture: size_px 15 is out of range; valid: 16..4096"));
  EXPECT_THAT(InvalidArgument(source, 4097), HasSubstr("size_px 4097 is out of range"));
  EXPECT_THAT(InvalidArgument(source, 0), HasSubstr("size_px 0 is out of range"));
}

// ---- Source structure errors --------------------------------------------------------------

TEST(RenderPicture, UnknownKindIsRejected) {
  EXPECT_EQ(InvalidArgument({{"emojii", "1F992"}}),
            "picture: unknown kind 'emojii'; valid: emoji, text, shape, flag, file");
  EXPECT_THAT(InvalidArgument({{"color", "#000000"}, {"picture", "x"}}),
              HasSubstr("unknown kind 'picture'"));
}

TEST(RenderPicture, SourceWithoutKindIsRejected) {
  EXPECT_THAT(InvalidArgument(json::object()),
              HasSubstr("picture: source {} names no kind; valid: emoji, text, shape, flag, file"));
  EXPECT_THAT(InvalidArgument({{"color", "#000000"}}), HasSubstr("names no kind"));
}

TEST(RenderPicture, SeveralKindsAreRejected) {
  EXPECT_THAT(InvalidArgument({{"emoji", "1F992"}, {"text", "7"}}),
              HasSubstr("names several kinds (emoji, text); give exactly one of: emoji, text, "
                        "shape, flag, file"));
}

TEST(RenderPicture, NonObjectSourceIsRejected) {
  EXPECT_THAT(InvalidArgument(json("1F992")),
              HasSubstr("picture: source must be a JSON object with one of the keys emoji, text, "
                        "shape, flag, file; got \"1F992\""));
  EXPECT_THAT(InvalidArgument(json::array({1, 2})), HasSubstr("got [1,2]"));
}

TEST(RenderPicture, UnknownFieldOfAKindIsRejected) {
  EXPECT_THAT(InvalidArgument({{"text", "7"}, {"colour", "#000000"}}),
              HasSubstr("picture: unknown field 'colour' in a text picture; valid: text, color"));
  EXPECT_THAT(InvalidArgument({{"emoji", "1F992"}, {"color", "#000000"}}),
              HasSubstr("unknown field 'color' in a emoji picture; valid: emoji"));
  EXPECT_THAT(InvalidArgument({{"shape", "star"}, {"size", 3}}),
              HasSubstr("unknown field 'size' in a shape picture; valid: shape, color, outline"));
}

TEST(RenderPicture, WrongJsonTypesNameTheField) {
  EXPECT_THAT(InvalidArgument({{"emoji", 0x1F992}}),
              HasSubstr("picture: field 'emoji' must be a string; got 129426"));
  EXPECT_THAT(InvalidArgument({{"text", 7}}), HasSubstr("field 'text' must be a string; got 7"));
  EXPECT_THAT(InvalidArgument({{"shape", json::array()}}),
              HasSubstr("field 'shape' must be a string; got []"));
  EXPECT_THAT(InvalidArgument({{"file", nullptr}}),
              HasSubstr("field 'file' must be a string; got null"));
  EXPECT_THAT(InvalidArgument({{"shape", "star"}, {"outline", "yes"}}),
              HasSubstr("field 'outline' must be true or false; got \"yes\""));
  EXPECT_THAT(InvalidArgument({{"flag", "france"}}),
              HasSubstr("field 'flag' must be an object with fields stripes, direction, weights, "
                        "aspect, cross, nordic_cross, triangle, disc, star; got \"france\""));
}

TEST(RenderPicture, BadColoursNameTheFieldAndValue) {
  EXPECT_THAT(InvalidArgument({{"shape", "star"}, {"color", "red"}}),
              HasSubstr("picture: field 'color' must be a colour '#RRGGBB' (hex); got \"red\""));
  EXPECT_THAT(InvalidArgument({{"text", "7"}, {"color", "#12345"}}),
              HasSubstr("field 'color' must be a colour '#RRGGBB' (hex); got \"#12345\""));
  EXPECT_THAT(InvalidArgument({{"text", "7"}, {"color", "#GG0000"}}), HasSubstr("got \"#GG0000\""));
  EXPECT_THAT(InvalidArgument({{"text", "7"}, {"color", "1A1A1A#"}}), HasSubstr("got \"1A1A1A#\""));
  EXPECT_THAT(InvalidArgument({{"shape", "star"}, {"color", 0xFF0000}}),
              HasSubstr("field 'color' must be a colour '#RRGGBB' (hex); got 16711680"));
}

// ---- Emoji --------------------------------------------------------------------------------

TEST(Emoji, GiraffeIsDrawnInTheMiddleOnWhite) {
  const scenes::ImageRgb8 image = RenderPicture({{"emoji", "1F992"}}, kSize);
  ExpectWhiteCorners(image);
  int coloured = 0;
  for (int y = 108; y < 148; ++y) {
    for (int x = 108; x < 148; ++x) coloured += !IsWhite(At(image, x, y));
  }
  EXPECT_GT(coloured, 400);  // of 1600
  // Its visible extent is scaled to 80 % of the card (205 px) and centred.
  const auto box = InkBox(image);
  EXPECT_NEAR(std::max(box[2] - box[0], box[3] - box[1]) + 1, 205, 2);
  EXPECT_NEAR(box[0] + box[2], kSize - 1, 2);
  EXPECT_NEAR(box[1] + box[3], kSize - 1, 2);
  // No black background: the transparent parts of the bitmap are white.
  EXPECT_LT(CountPixels(image, {0, 0, 0}), 10);
}

TEST(Emoji, IsUprightAndNotMirrored) {
  // Noto's giraffe faces left: its head is in the top left of the picture.
  const scenes::ImageRgb8 image = RenderPicture({{"emoji", "1F992"}}, kSize);
  const auto box = InkBox(image);
  EXPECT_LT(MeanInkX(image, box[1], box[1] + (box[3] - box[1]) / 5), 100);
}

TEST(Emoji, RedAppleIsMostlyRed) {
  const scenes::ImageRgb8 image = RenderPicture({{"emoji", "1F34E"}}, kSize);
  ExpectWhiteCorners(image);
  EXPECT_FALSE(IsWhite(At(image, kSize / 2, kSize / 2)));
  int ink = 0, red = 0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const Rgb p = At(image, x, y);
      if (p[0] + p[1] + p[2] > 700) continue;  // white and faint edges
      ++ink;
      red += p[0] > 180 && p[0] > p[1] + 80 && p[0] > p[2] + 80;
    }
  }
  EXPECT_GT(ink, kSize * kSize / 3);
  EXPECT_GT(red, ink * 6 / 10) << red << " red of " << ink;
}

TEST(Emoji, CodePointSpellingsAreEquivalent) {
  const scenes::ImageRgb8 reference = RenderPicture({{"emoji", "1F992"}}, 64);
  for (const char* spelling : {"1f992", "U+1F992", "u+1f992", "01F992"}) {
    EXPECT_TRUE(RenderPicture({{"emoji", spelling}}, 64) == reference) << spelling;
  }
  EXPECT_FALSE(RenderPicture({{"emoji", "1F34E"}}, 64) == reference);
}

TEST(Emoji, CodePointMissingFromTheFontIsRejected) {
  EXPECT_EQ(InvalidArgument({{"emoji", "41"}}),
            "picture: emoji U+0041 is not in NotoColorEmoji.ttf (fonts-noto-color-emoji)");
  EXPECT_THAT(InvalidArgument({{"emoji", "E000"}}), HasSubstr("emoji U+E000 is not in"));
}

TEST(Emoji, SequencesNeedSingleSpacesBetweenCodePoints) {
  for (const char* sequence :
       {"1F468-200D-1F469", "1F44D_1F3FD", "0031,FE0F,20E3", "1F1EB+1F1F7", "1F1EB,1F1F7"}) {
    EXPECT_THAT(InvalidArgument({{"emoji", sequence}}),
                HasSubstr("' separates code points with something other than single spaces; "
                          "valid: hex code points separated by spaces, e.g. '1F992' or "
                          "'1F1EB 1F1F7' (a flag)"))
        << sequence;
  }
  for (const char* sequence : {"1F1EB  1F1F7", " 1F1EB 1F1F7", "1F1EB 1F1F7 ", " 1F992", " "}) {
    EXPECT_EQ(InvalidArgument({{"emoji", sequence}}),
              "picture: emoji '" + std::string(sequence) +
                  "' has an empty code point; valid: hex code points separated by single spaces, "
                  "e.g. '1F1EB 1F1F7'")
        << sequence;
  }
  EXPECT_THAT(InvalidArgument({{"emoji", "1F1EB 1F1FG"}}),
              HasSubstr("picture: emoji '1F1EB 1F1FG' has '1F1FG', which is not a hex code "
                        "point; valid: one code point in hex, e.g. '1F992' or 'U+1F992', or "
                        "several separated by spaces, e.g. '1F1EB 1F1F7'"));
  EXPECT_THAT(InvalidArgument({{"emoji", "1F1EB D800"}}),
              HasSubstr("emoji '1F1EB D800' has 'D800', which is not a Unicode scalar value"));
}

// The share of the pixels in [x0, x1] x [y0, y1] (inclusive) of `image` for which `is` holds.
template <typename Pred>
double Share(const scenes::ImageRgb8& image, int x0, int x1, int y0, int y1, Pred is) {
  int n = 0, yes = 0;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x, ++n) yes += is(At(image, x, y));
  }
  return static_cast<double>(yes) / n;
}

TEST(EmojiSequence, FranceIsBlueWhiteRedFromHoistToFly) {
  const scenes::ImageRgb8 image = RenderPicture({{"emoji", "1F1EB 1F1F7"}}, kSize);
  ExpectWhiteCorners(image);
  // The flag's visible extent is scaled to 80 % of the card (205 px) and
  // centred, as for any emoji; it is wider than high.
  const auto [x0, y0, x1, y1] = InkBox(image);
  EXPECT_NEAR(x1 - x0 + 1, 205, 2);
  EXPECT_NEAR(x0 + x1, kSize - 1, 2);
  EXPECT_LT(y1 - y0 + 1, 180);
  EXPECT_GT(y1 - y0 + 1, 110);
  // The middle half of each third of the flag, over the middle half of its
  // height (Noto's flags wave, so the stripes' edges are not straight).
  const int third = (x1 - x0 + 1) / 3, band = (y1 - y0 + 1) / 4;
  const int cy = (y0 + y1) / 2;
  const auto part = [&](int k, auto is) {
    const int left = x0 + k * third;
    return Share(image, left + third / 4, left + 3 * third / 4, cy - band, cy + band, is);
  };
  const auto blue = [](const Rgb& p) { return p[2] > 120 && p[2] > p[0] + 80 && p[2] > p[1] + 40; };
  const auto white = [](const Rgb& p) { return p[0] > 235 && p[1] > 235 && p[2] > 235; };
  const auto red = [](const Rgb& p) { return p[0] > 160 && p[0] > p[1] + 100 && p[0] > p[2] + 60; };
  EXPECT_GT(part(0, blue), 0.95);
  EXPECT_GT(part(1, white), 0.95);
  EXPECT_GT(part(2, red), 0.95);
  EXPECT_LT(part(0, red) + part(0, white), 0.01);
  EXPECT_LT(part(2, blue) + part(2, white), 0.01);
}

TEST(EmojiSequence, IsDeterministicAndEachFlagIsItsOwn) {
  const json france = {{"emoji", "1F1EB 1F1F7"}};
  const scenes::ImageRgb8 a = RenderPicture(france, kSize);
  EXPECT_TRUE(RenderPicture(france, kSize) == a);
  EXPECT_TRUE(RenderPicture({{"emoji", "U+1F1EB u+1f1f7"}}, kSize) == a);
  EXPECT_FALSE(RenderPicture({{"emoji", "1F1E9 1F1EA"}}, kSize) == a);  // Germany
  EXPECT_FALSE(RenderPicture({{"emoji", "1F1EF 1F1F5"}}, kSize) == a);  // Japan
  // Not the regional indicator letter F on its own.
  EXPECT_FALSE(RenderPicture({{"emoji", "1F1EB"}}, kSize) == a);
}

TEST(EmojiSequence, KeycapsSkinTonesZwjAndFe0fAreOneGlyph) {
  for (const char* sequence : {"0023 FE0F 20E3", "1F44D 1F3FD", "1F468 200D 1F469 200D 1F467",
                               "1F3F4 E0067 E0062 E0065 E006E E0067 E007F", "2764 FE0F"}) {
    const scenes::ImageRgb8 image = RenderPicture({{"emoji", sequence}}, 64);
    EXPECT_GT(CountNonWhite(image), 64 * 64 / 5) << sequence;
  }
  EXPECT_FALSE(RenderPicture({{"emoji", "1F44D 1F3FD"}}, 64) ==
               RenderPicture({{"emoji", "1F44D"}}, 64));
  // A variation selector the font does not ligate is dropped: the giraffe.
  EXPECT_TRUE(RenderPicture({{"emoji", "1F992 FE0F"}}, 64) ==
              RenderPicture({{"emoji", "1F992"}}, 64));
}

// A single code point keeps the path it had before sequences (a cmap look-up,
// no shaping): the cached PNGs and the benchmark's pictures are these bytes.
TEST(EmojiSequence, SingleCodePointsKeepTheirBytes) {
  for (const char32_t cp : {U'\U0001F992', U'\U0001F34E', U'\u2764', U'#', U'\U0001F1EB'}) {
    const scenes::ImageRgb8 single = internal::RenderEmoji(cp, 96, internal::EmojiFont());
    const scenes::ImageRgb8 shaped =
        internal::RenderEmojiSequence(std::u32string(1, cp), 96, internal::EmojiFont());
    EXPECT_TRUE(shaped == single) << static_cast<unsigned>(cp);
  }
  EXPECT_TRUE(RenderPicture({{"emoji", "1F992"}}, kSize) ==
              internal::RenderEmoji(0x1F992, kSize, internal::EmojiFont()));
  // Pinned from the renderer before sequences, with Debian 12's
  // fonts-noto-color-emoji 2.042, libfreetype6 2.12.1 and OpenCV 4.6. If a
  // package update changes them, bump kRendererVersion (pictures.cc) so old
  // cached PNGs are not reused, and pin the new digests.
  const auto digest = [](const json& source, int size_px) {
    const scenes::ImageRgb8 image = RenderPicture(source, size_px);
    return common::Sha256Digest(std::string(image.data.begin(), image.data.end()));
  };
  EXPECT_EQ(digest({{"emoji", "1F992"}}, kSize),
            "sha256:1a91d81bf07c466c17680223e57938fbac99bb957953dd8e047576ee14dff19b");
  EXPECT_EQ(digest({{"emoji", "1F34E"}}, 64),
            "sha256:2bf13258fcb40447153ce2fee0b7428a5a9b125c666a9d9c6363d20a95e07f14");
}

TEST(EmojiSequence, SequenceWithoutOneGlyphIsRejected) {
  EXPECT_EQ(InvalidArgument({{"emoji", "1F992 1F992"}}),
            "picture: emoji sequence U+1F992 U+1F992 has no single glyph in NotoColorEmoji.ttf "
            "(fonts-noto-color-emoji): it shapes into 2 glyphs; valid: a sequence the font draws "
            "as one emoji (a flag, keycap, skin tone, ZWJ sequence or FE0F variant)");
  EXPECT_THAT(InvalidArgument({{"emoji", "1F992 200D 1F992"}}),
              HasSubstr("emoji sequence U+1F992 U+200D U+1F992 has no single glyph in "
                        "NotoColorEmoji.ttf (fonts-noto-color-emoji): it shapes into 2 glyphs"));
  EXPECT_THAT(InvalidArgument({{"emoji", "E000 E001"}}),
              HasSubstr("emoji sequence U+E000 U+E001 has no single glyph"));
  EXPECT_EQ(InvalidArgument({{"emoji", "E000 FE0F"}}),
            "picture: emoji U+E000 U+FE0F is not in NotoColorEmoji.ttf (fonts-noto-color-emoji)");
  EXPECT_EQ(ErrorOf<std::invalid_argument>(
                [] { internal::RenderEmojiSequence(U"", 64, internal::EmojiFont()); }),
            "picture: emoji sequence is empty; valid: one or more code points");
}

TEST(EmojiSequence, CachedUnderItsOwnName) {
  const fs::path dir = TestDir();
  const json france = {{"emoji", "1F1EB 1F1F7"}};
  const std::string path = CachedPicture(france, dir.string());
  EXPECT_THAT(fs::path(path).filename().string(), MatchesRegex("emoji-[0-9a-f]{16}\\.png"));
  EXPECT_NE(path, CachedPicture({{"emoji", "1F1EB"}}, dir.string()));
  EXPECT_TRUE(scenes::ReadImageRgb(path) == RenderPicture(france, 256));
}

TEST(EmojiSequence, MissingFontNamesThePathAndPackage) {
  const internal::FontFile font{"/nonexistent/NotoColorEmoji.ttf", "fonts-noto-color-emoji"};
  EXPECT_EQ(ErrorOf<std::runtime_error>(
                [&] { internal::RenderEmojiSequence(U"\U0001F1EB\U0001F1F7", 64, font); }),
            "picture: font file '/nonexistent/NotoColorEmoji.ttf' is missing; install the Debian "
            "package fonts-noto-color-emoji");
}

TEST(Emoji, MalformedCodePointsAreRejected) {
  EXPECT_THAT(InvalidArgument({{"emoji", "1F99G"}}),
              HasSubstr("picture: emoji '1F99G' is not a hex code point; valid: one code point "
                        "in hex, e.g. '1F992' or 'U+1F992'"));
  EXPECT_THAT(InvalidArgument({{"emoji", ""}}), HasSubstr("emoji '' is not a hex code point"));
  EXPECT_THAT(InvalidArgument({{"emoji", "U+"}}), HasSubstr("is not a hex code point"));
  EXPECT_THAT(InvalidArgument({{"emoji", "\xF0\x9F\xA6\x92"}}),
              HasSubstr("is not a hex code point"));  // the character itself
  EXPECT_THAT(InvalidArgument({{"emoji", "1234567"}}), HasSubstr("is not a hex code point"));
  EXPECT_THAT(InvalidArgument({{"emoji", "110000"}}),
              HasSubstr("emoji '110000' is not a Unicode scalar value"));
  EXPECT_THAT(InvalidArgument({{"emoji", "D800"}}), HasSubstr("is not a Unicode scalar value"));
}

TEST(Emoji, MissingFontNamesThePathAndPackage) {
  const internal::FontFile font{"/nonexistent/NotoColorEmoji.ttf", "fonts-noto-color-emoji"};
  EXPECT_EQ(ErrorOf<std::runtime_error>([&] { internal::RenderEmoji(0x1F992, 64, font); }),
            "picture: font file '/nonexistent/NotoColorEmoji.ttf' is missing; install the Debian "
            "package fonts-noto-color-emoji");
}

TEST(Emoji, FontWithoutColourBitmapsIsRejected) {
  const internal::FontFile font = internal::TextFont();  // outlines only
  EXPECT_THAT(ErrorOf<std::runtime_error>([&] { internal::RenderEmoji(0x37, 64, font); }),
              HasSubstr("has no colour bitmap strike"));
}

// ---- Text ---------------------------------------------------------------------------------

TEST(Text, SevenIsDarkInTheMiddleAndFitsTheCard) {
  const scenes::ImageRgb8 image = RenderPicture({{"text", "7"}}, kSize);
  ExpectWhiteCorners(image);
  int dark = 0;
  for (int y = 118; y < 138; ++y) {
    for (int x = 118; x < 138; ++x) dark += At(image, x, y)[0] < 80;
  }
  EXPECT_GT(dark, 20);
  // The default colour, #1A1A1A, where glyphs cover pixels fully.
  EXPECT_GT(CountPixels(image, Hex(0x1A1A1A)), 3000);
  // The ink is fitted to 80 % of the card (204 px) in its larger extent, centred.
  const auto box = InkBox(image);
  EXPECT_NEAR(box[3] - box[1] + 1, 204, 2);
  EXPECT_LT(box[2] - box[0], box[3] - box[1]);
  EXPECT_NEAR(box[0] + box[2], kSize - 1, 2);
  EXPECT_NEAR(box[1] + box[3], kSize - 1, 2);
}

TEST(Text, IsUprightAndNotMirrored) {
  // A "7": the bar is at the top, the stem ends left of centre at the bottom.
  const scenes::ImageRgb8 image = RenderPicture({{"text", "7"}}, kSize);
  const auto box = InkBox(image);
  const int h = box[3] - box[1];
  int top = 0, bottom = 0;
  MeanInkX(image, box[1], box[1] + h / 10, &top);
  const double bottom_x = MeanInkX(image, box[3] - h / 10, box[3], &bottom);
  EXPECT_GT(top, 2 * bottom);
  EXPECT_LT(bottom_x, kSize / 2 - 10);
}

TEST(Text, WordIsFittedToTheWidthInItsColour) {
  const scenes::ImageRgb8 image = RenderPicture({{"text", "CAT"}, {"color", "#D02020"}}, kSize);
  const auto box = InkBox(image);
  EXPECT_NEAR(box[2] - box[0] + 1, 204, 2);
  EXPECT_LT(box[3] - box[1], (box[2] - box[0]) / 2);
  EXPECT_GT(CountPixels(image, Hex(0xD02020)), 2000);
  // Antialiased: grey levels between the ink and white occur, nothing else.
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const Rgb p = At(image, x, y);
      EXPECT_GE(p[0], 0xD0);
      ASSERT_EQ(p[1], p[2]);
    }
  }
}

TEST(Text, LinesAreStacked) {
  const scenes::ImageRgb8 one = RenderPicture({{"text", "AB"}}, kSize);
  const scenes::ImageRgb8 two = RenderPicture({{"text", "A\nB"}}, kSize);
  const auto b1 = InkBox(one), b2 = InkBox(two);
  EXPECT_GT(b1[2] - b1[0], b1[3] - b1[1]);  // one line: wider than high
  EXPECT_LT(b2[2] - b2[0], b2[3] - b2[1]);  // two lines: higher than wide
  // A blank row between the lines.
  bool gap = false;
  for (int y = b2[1]; y <= b2[3] && !gap; ++y) {
    bool blank = true;
    for (int x = 0; x < kSize && blank; ++x) blank = IsWhite(At(two, x, y));
    gap = blank;
  }
  EXPECT_TRUE(gap);
}

TEST(Text, SymbolsAndNonAsciiRender) {
  for (const char* text : {"+", "%", "\xCF\x80", "50%", "\xC3\x9C"}) {  // π, Ü
    const scenes::ImageRgb8 image = RenderPicture({{"text", text}}, 64);
    EXPECT_GT(CountNonWhite(image), 100) << text;
    ExpectWhiteCorners(image);
  }
}

TEST(Text, CharacterMissingFromTheFontIsRejected) {
  EXPECT_EQ(InvalidArgument({{"text", "\xE7\x8C\xAB"}}),  // 猫
            "picture: text character U+732B is not in DejaVuSans-Bold.ttf (fonts-dejavu-core)");
}

TEST(Text, EmptyBlankAndInvalidTextIsRejected) {
  EXPECT_THAT(InvalidArgument({{"text", ""}}), HasSubstr("picture: field 'text' is empty"));
  EXPECT_THAT(InvalidArgument({{"text", "  \n "}}),
              HasSubstr("picture: text has no visible characters"));
  EXPECT_THAT(InvalidArgument({{"text", "ab\xFF"}}),
              HasSubstr("picture: field 'text' is not valid UTF-8 at byte 2"));
  EXPECT_THAT(InvalidArgument({{"text", "\xC0\xB7"}}), HasSubstr("not valid UTF-8 at byte 0"));
  EXPECT_THAT(InvalidArgument({{"text", "x\xE2\x82"}}), HasSubstr("not valid UTF-8 at byte 1"));
}

TEST(Text, MissingFontNamesThePathAndPackage) {
  const internal::FontFile font{"/nonexistent/DejaVuSans-Bold.ttf", "fonts-dejavu-core"};
  EXPECT_EQ(ErrorOf<std::runtime_error>([&] {
              internal::RenderText({U"7"}, {0, 0, 0}, 64, font);
            }),
            "picture: font file '/nonexistent/DejaVuSans-Bold.ttf' is missing; install the "
            "Debian package fonts-dejavu-core");
}

// ---- Shapes -------------------------------------------------------------------------------

TEST(Shape, NamesAreTheDocumentedOnes) { EXPECT_EQ(internal::ShapeNames(), kShapes); }

TEST(Shape, EachIsFilledWithItsColourAtTheCentre) {
  const Rgb blue = Hex(0x2060D0);
  for (const std::string& name : kShapes) {
    const scenes::ImageRgb8 image = RenderPicture({{"shape", name}, {"color", "#2060D0"}}, kSize);
    ExpectWhiteCorners(image);
    if (name != "ring" && name != "crescent") {
      EXPECT_EQ(At(image, 128, 128), blue) << name;
    }
    // About 80 % of the card (squares and octagons a little less), centred.
    const auto box = InkBox(image);
    const int extent = std::max(box[2] - box[0], box[3] - box[1]) + 1;
    EXPECT_GE(extent, 183) << name;
    EXPECT_LE(extent, 207) << name;
    EXPECT_NEAR(box[0] + box[2], kSize - 1, 2) << name;
    EXPECT_NEAR(box[1] + box[3], kSize - 1, 2) << name;
    // Only the colour, white and blends of the two.
    for (int y = 0; y < kSize; y += 3) {
      for (int x = 0; x < kSize; x += 3) {
        const Rgb p = At(image, x, y);
        ASSERT_GE(p[0], blue[0]) << name;
        ASSERT_GE(p[1], blue[1]) << name;
        ASSERT_GE(p[2], blue[2]) << name;
      }
    }
  }
}

TEST(Shape, RingAndCrescentAreColouredOnTheStrokeAndWhiteInside) {
  const Rgb red = Hex(0xD02020);
  // Ring: outer radius 0.4 x 256 = 102 px, inner 0.62 of that = 63 px.
  const auto ring = RenderPicture({{"shape", "ring"}, {"color", "#D02020"}}, kSize);
  EXPECT_EQ(At(ring, 128, 128), kWhite);
  EXPECT_EQ(At(ring, 128 - 83, 128), red);
  EXPECT_EQ(At(ring, 128 + 83, 128), red);
  EXPECT_EQ(At(ring, 128, 128 - 83), red);
  // Crescent: thick on the left, opening to the right; the card centre is in the bite.
  const auto crescent = RenderPicture({{"shape", "crescent"}, {"color", "#D02020"}}, kSize);
  EXPECT_EQ(At(crescent, 128, 128), kWhite);
  EXPECT_EQ(At(crescent, 80, 128), red);
  EXPECT_EQ(At(crescent, 200, 128), kWhite);
}

TEST(Shape, ArrowAndTrianglePointUp) {
  for (const char* name : {"arrow", "triangle"}) {
    const auto image = RenderPicture({{"shape", name}, {"color", "#000000"}}, kSize);
    const auto box = InkBox(image);
    const auto width_at = [&](int y) {
      int n = 0;
      for (int x = 0; x < kSize; ++x) n += At(image, x, y)[0] < 128;
      return n;
    };
    EXPECT_LT(width_at(box[1] + 5), 30) << name;  // the tip
    EXPECT_GT(width_at(box[1] + 5), 0) << name;
    EXPECT_GT(width_at(box[3] - 5), width_at(box[1] + 5) * 3) << name;  // the base
  }
}

TEST(Shape, OutlineIsAThickStrokeAlongTheEdge) {
  const Rgb green = Hex(0x20A040);
  for (const std::string& name : kShapes) {
    const auto filled = RenderPicture({{"shape", name}, {"color", "#20A040"}}, kSize);
    const auto outline =
        RenderPicture({{"shape", name}, {"color", "#20A040"}, {"outline", true}}, kSize);
    const int n_filled = CountPixels(filled, green), n_outline = CountPixels(outline, green);
    EXPECT_LT(n_outline, n_filled) << name;
    EXPECT_GT(n_outline, 1500) << name;                      // 6 % of the card thick
    EXPECT_TRUE(InkBox(outline) == InkBox(filled)) << name;  // the stroke is inside the shape
  }
  // Circle: radius 102 px, a stroke of 15 px inside it.
  const auto circle =
      RenderPicture({{"shape", "circle"}, {"color", "#20A040"}, {"outline", true}}, kSize);
  EXPECT_EQ(At(circle, 128, 128), kWhite);
  EXPECT_EQ(At(circle, 128 - 95, 128), green);
  EXPECT_EQ(At(circle, 128, 128 + 95), green);
  EXPECT_EQ(At(circle, 128 - 80, 128), kWhite);
  const auto square =
      RenderPicture({{"shape", "square"}, {"color", "#20A040"}, {"outline", true}}, kSize);
  EXPECT_EQ(At(square, 128, 128), kWhite);
}

TEST(Shape, OutlineFalseIsTheFilledShape) {
  EXPECT_TRUE(RenderPicture({{"shape", "star"}, {"outline", false}}, 64) ==
              RenderPicture({{"shape", "star"}}, 64));
}

TEST(Shape, DefaultColourIsNearBlack) {
  EXPECT_EQ(At(RenderPicture({{"shape", "circle"}}, kSize), 128, 128), Hex(0x1A1A1A));
}

TEST(Shape, UnknownShapeListsTheValidNames) {
  EXPECT_EQ(InvalidArgument({{"shape", "hexagram"}}),
            "picture: unknown shape 'hexagram'; valid: circle, square, triangle, star, hexagon, "
            "pentagon, diamond, heart, cross, crescent, arrow, ring, semicircle, octagon, "
            "rectangle, oval");
  EXPECT_THAT(ErrorOf<std::invalid_argument>([] {
                internal::DrawShape("Circle", {0, 0, 0}, false, 64);
              }),
              HasSubstr("unknown shape 'Circle'; valid: circle, square"));
}

// ---- Flags --------------------------------------------------------------------------------

TEST(Flag, FrenchTricolourIsBlueWhiteRedFromTheHoist) {
  const auto image = RenderPicture(FrenchFlag(), kSize);
  const int y = kSize / 2;
  EXPECT_EQ(At(image, kFlagX0 + kFlagW / 6, y), Hex(0x0055A4));
  EXPECT_EQ(At(image, kSize / 2, y), kWhite);
  EXPECT_EQ(At(image, kFlagX0 + kFlagW * 5 / 6, y), Hex(0xEF4135));
  // The grey frame: 2 px inside the flag's edge, white card outside.
  const Rgb grey = Hex(0x888888);
  EXPECT_EQ(At(image, kFlagX0, y), grey);
  EXPECT_EQ(At(image, kFlagX0 + 1, y), grey);
  EXPECT_EQ(At(image, kFlagX0 + 2, y), Hex(0x0055A4));
  EXPECT_EQ(At(image, kFlagX0 - 1, y), kWhite);
  EXPECT_EQ(At(image, kSize / 2, kFlagY0), grey);  // frames the white stripe too
  EXPECT_EQ(At(image, kSize / 2, kFlagY0 + kFlagH - 1), grey);
  EXPECT_EQ(At(image, kSize / 2, kFlagY0 - 1), kWhite);
  EXPECT_EQ(At(image, kSize / 2, kFlagY0 + kFlagH), kWhite);
  EXPECT_EQ(At(image, kFlagX0 + kFlagW - 1, y), grey);
  EXPECT_EQ(At(image, kFlagX0 + kFlagW, y), kWhite);
  // 3:2, 86 % of the card: exactly the frame's extent.
  const auto box = InkBox(image);
  EXPECT_EQ(box,
            (std::array<int, 4>{kFlagX0, kFlagY0, kFlagX0 + kFlagW - 1, kFlagY0 + kFlagH - 1}));
}

TEST(Flag, HorizontalStripesRunFromTheTopAndDefaultToEqualWidths) {
  const auto image = RenderPicture(
      json::parse(R"({"flag": {"stripes": ["#000000", "#DD0000", "#FFCE00"]}})"), kSize);
  const int x = kSize / 2;
  EXPECT_EQ(At(image, x, kFlagY0 + kFlagH / 6), Hex(0x000000));
  EXPECT_EQ(At(image, x, kSize / 2), Hex(0xDD0000));
  EXPECT_EQ(At(image, x, kFlagY0 + kFlagH * 5 / 6), Hex(0xFFCE00));
  EXPECT_TRUE(image == RenderPicture(json::parse(R"({"flag": {"stripes":
      ["#000000", "#DD0000", "#FFCE00"], "direction": "horizontal"}})"),
                                     kSize));
}

TEST(Flag, WeightsSetStripeSizes) {
  const auto image =
      RenderPicture(json::parse(R"({"flag": {"stripes": ["#AA151B", "#F1BF00", "#AA151B"],
                               "weights": [1, 2, 1]}})"),
                    kSize);
  const int x = kSize / 2;
  EXPECT_EQ(At(image, x, kFlagY0 + kFlagH * 20 / 100), Hex(0xAA151B));
  EXPECT_EQ(At(image, x, kFlagY0 + kFlagH * 30 / 100), Hex(0xF1BF00));  // red if equal
  EXPECT_EQ(At(image, x, kFlagY0 + kFlagH * 70 / 100), Hex(0xF1BF00));
  EXPECT_EQ(At(image, x, kFlagY0 + kFlagH * 80 / 100), Hex(0xAA151B));
}

TEST(Flag, DiscIsCentredWithRadiusThreeTenthsOfTheHeight) {
  const auto image =
      RenderPicture(json::parse(R"({"flag": {"stripes": ["#FFFFFF"], "disc": "#BC002D"}})"), kSize);
  const Rgb red = Hex(0xBC002D);
  EXPECT_EQ(At(image, 128, 128), red);
  const int r = kFlagH * 3 / 10;  // 44 px
  EXPECT_EQ(At(image, 128 + r - 3, 128), red);
  EXPECT_EQ(At(image, 128 - r + 3, 128), red);
  EXPECT_EQ(At(image, 128, 128 - r + 3), red);
  EXPECT_EQ(At(image, 128 + r + 3, 128), kWhite);
  EXPECT_EQ(At(image, 128, 128 + r + 3), kWhite);
  EXPECT_EQ(At(image, kFlagX0 + 20, 128), kWhite);
}

TEST(Flag, CrossesTriangleAndStar) {
  const Rgb red = Hex(0xC8102E);
  const auto cross = RenderPicture(
      json::parse(R"({"flag": {"stripes": ["#FFFFFF"], "cross": "#C8102E"}})"), kSize);
  EXPECT_EQ(At(cross, 128, 128), red);
  EXPECT_EQ(At(cross, kFlagX0 + 6, 128), red);  // the bar reaches the hoist
  EXPECT_EQ(At(cross, 128, kFlagY0 + 4), red);  // and the top
  EXPECT_EQ(At(cross, kFlagX0 + 30, kFlagY0 + 30), kWhite);
  const int half_bar = kFlagH / 10;  // bars h/5 thick
  EXPECT_EQ(At(cross, kFlagX0 + 30, 128 - half_bar + 3), red);
  EXPECT_EQ(At(cross, kFlagX0 + 30, 128 + half_bar - 3), red);
  EXPECT_EQ(At(cross, kFlagX0 + 30, 128 + half_bar + 3), kWhite);
  EXPECT_EQ(At(cross, 128 + half_bar + 3, kFlagY0 + 30), kWhite);

  const auto nordic = RenderPicture(
      json::parse(R"({"flag": {"stripes": ["#C8102E"], "nordic_cross": "#FFFFFF"}})"), kSize);
  const int bar_x = kFlagX0 + kFlagH / 2;  // 3h/7..4h/7 from the hoist
  EXPECT_EQ(At(nordic, bar_x, kFlagY0 + 10), kWhite);
  EXPECT_EQ(At(nordic, 128, 128), kWhite);        // the horizontal bar
  EXPECT_EQ(At(nordic, 128, kFlagY0 + 20), red);  // fly of the vertical bar
  EXPECT_EQ(At(nordic, kFlagX0 + 20, kFlagY0 + 20), red);

  const auto triangle = RenderPicture(
      json::parse(R"({"flag": {"stripes": ["#FFFFFF", "#D7141A"], "triangle": "#11457E"}})"),
      kSize);
  EXPECT_EQ(At(triangle, kFlagX0 + 10, 128), Hex(0x11457E));
  EXPECT_EQ(At(triangle, kFlagX0 + kFlagW / 2 - 10, 128), Hex(0x11457E));  // apex at half
  EXPECT_EQ(At(triangle, kFlagX0 + kFlagW / 2 + 10, 128 - 20), kWhite);
  EXPECT_EQ(At(triangle, kFlagX0 + kFlagW / 2 + 10, 128 + 20), Hex(0xD7141A));

  const auto star =
      RenderPicture(json::parse(R"({"flag": {"stripes": ["#DA251D"], "star": "#FFFF00"}})"), kSize);
  EXPECT_EQ(At(star, 128, 128), Hex(0xFFFF00));
  EXPECT_EQ(At(star, 128, 128 - 40), Hex(0xFFFF00));  // the upper point (radius 44 px)
  EXPECT_EQ(At(star, 128, 128 + 40), Hex(0xDA251D));  // between the lower points
  EXPECT_EQ(At(star, kFlagX0 + 20, kFlagY0 + 20), Hex(0xDA251D));
}

TEST(Flag, BadFlagsAreRejected) {
  EXPECT_THAT(InvalidArgument(json::parse(R"({"flag": {"stripes": ["#0055A4", "#FFFFF"]}})")),
              HasSubstr("picture: field 'flag.stripes[1]' must be a colour '#RRGGBB' (hex); "
                        "got \"#FFFFF\""));
  EXPECT_THAT(InvalidArgument(json::parse(R"({"flag": {"stripes": []}})")),
              HasSubstr("field 'flag.stripes' must be a non-empty array of colours '#RRGGBB'; "
                        "got []"));
  EXPECT_THAT(InvalidArgument(json::parse(R"({"flag": {"disc": "#BC002D"}})")),
              HasSubstr("field 'flag.stripes' must be a non-empty array of colours '#RRGGBB'; "
                        "got nothing"));
  EXPECT_THAT(InvalidArgument(json::parse(R"({"flag": {"stripes": "#FFFFFF"}})")),
              HasSubstr("got \"#FFFFFF\""));
  EXPECT_THAT(InvalidArgument(
                  json::parse(R"({"flag": {"stripes": ["#FFFFFF"], "direction": "diagonal"}})")),
              HasSubstr("picture: field 'flag.direction' is 'diagonal'; valid: horizontal, "
                        "vertical"));
  EXPECT_THAT(InvalidArgument(json::parse(R"({"flag": {"stripes": ["#FFFFFF"], "direction": 1}})")),
              HasSubstr("field 'flag.direction' must be a string; got 1"));
  EXPECT_THAT(InvalidArgument(
                  json::parse(R"({"flag": {"stripes": ["#FFFFFF", "#000000"], "weights": [1]}})")),
              HasSubstr("field 'flag.weights' must be an array of 2 positive numbers, one per "
                        "stripe; got [1]"));
  EXPECT_THAT(InvalidArgument(json::parse(
                  R"({"flag": {"stripes": ["#FFFFFF", "#000000"], "weights": [1, 0]}})")),
              HasSubstr("field 'flag.weights[1]' must be a positive number; got 0"));
  EXPECT_THAT(InvalidArgument(json::parse(
                  R"({"flag": {"stripes": ["#FFFFFF", "#000000"], "weights": [1, "2"]}})")),
              HasSubstr("field 'flag.weights[1]' must be a positive number; got \"2\""));
  EXPECT_THAT(InvalidArgument(json::parse(R"({"flag": {"stripes": ["#FFFFFF"], "stars": 1}})")),
              HasSubstr("picture: unknown field 'flag.stars'; valid: stripes, direction, "
                        "weights, aspect, cross, nordic_cross, triangle, disc, star"));
  for (const char* emblem : {"disc", "cross", "nordic_cross", "triangle", "star"}) {
    json source = json::parse(R"({"flag": {"stripes": ["#FFFFFF"]}})");
    source["flag"][emblem] = "red";
    EXPECT_THAT(InvalidArgument(source),
                HasSubstr("field 'flag." + std::string(emblem) +
                          "' must be a colour '#RRGGBB' (hex); got \"red\""));
  }
}

TEST(Flag, EmblemSizesAndAspectCanBeGiven) {
  // Switzerland: a plus 0.1875 h thick, 0.625 h from end to end, on a square flag.
  const auto swiss = RenderPicture(json::parse(R"({"flag": {"stripes": ["#DA291C"], "aspect": 1,
      "cross": {"color": "#FFFFFF", "width": 0.1875, "length": 0.625}}})"),
                                   kSize);
  const int side = kFlagH;  // as high as a 3:2 flag
  const auto box = InkBox(swiss);
  EXPECT_EQ(box, (std::array<int, 4>{(kSize - side) / 2, kFlagY0, (kSize - side) / 2 + side - 1,
                                     kFlagY0 + kFlagH - 1}));
  const Rgb red = Hex(0xDA291C);
  const int arm = static_cast<int>(0.625 * side / 2);  // 45 px
  EXPECT_EQ(At(swiss, 128, 128), kWhite);
  EXPECT_EQ(At(swiss, 128 - arm + 3, 128), kWhite);
  EXPECT_EQ(At(swiss, 128 - arm - 3, 128), red);  // the arms stop short of the edge
  EXPECT_EQ(At(swiss, 128, 128 + arm + 3), red);
  EXPECT_EQ(At(swiss, 128 + 20, 128 + 20), red);  // between the arms

  // Sweden: bars 0.2 h thick, the vertical one centred 0.375 w from the hoist.
  const auto sweden = RenderPicture(json::parse(R"({"flag": {"stripes": ["#006AA7"],
      "nordic_cross": {"color": "#FECC00", "width": 0.2, "offset": 0.375}}})"),
                                    kSize);
  const int bar_x = kFlagX0 + static_cast<int>(0.375 * kFlagW);
  EXPECT_EQ(At(sweden, bar_x, kFlagY0 + 10), Hex(0xFECC00));
  EXPECT_EQ(At(sweden, bar_x + 18, kFlagY0 + 10), Hex(0x006AA7));
  EXPECT_EQ(At(sweden, bar_x - 18, kFlagY0 + 10), Hex(0x006AA7));
  EXPECT_EQ(At(sweden, kFlagX0 + 5, 128 + 11), Hex(0xFECC00));
  EXPECT_EQ(At(sweden, kFlagX0 + 5, 128 + 18), Hex(0x006AA7));

  // A disc given as an object with the default radius is the same as a colour.
  EXPECT_TRUE(RenderPicture(json::parse(R"({"flag": {"stripes": ["#FFFFFF"],
                  "disc": {"color": "#BC002D", "radius": 0.3}}})"),
                            kSize) == RenderPicture(json::parse(R"({"flag": {"stripes": ["#FFFFFF"],
                  "disc": "#BC002D"}})"),
                                                    kSize));
  // An off-centre disc (Bangladesh) and a short triangle.
  const auto bangladesh = RenderPicture(json::parse(R"({"flag": {"stripes": ["#006A4E"],
      "disc": {"color": "#F42A41", "radius": 0.2, "offset": 0.45}}})"),
                                        kSize);
  EXPECT_EQ(At(bangladesh, kFlagX0 + static_cast<int>(0.45 * kFlagW) - 25, 128), Hex(0xF42A41));
  EXPECT_EQ(At(bangladesh, kFlagX0 + static_cast<int>(0.45 * kFlagW) + 33, 128), Hex(0x006A4E));
  const auto triangle = RenderPicture(json::parse(R"({"flag": {"stripes": ["#FFFFFF"],
      "triangle": {"color": "#000000", "depth": 0.25}}})"),
                                      kSize);
  EXPECT_EQ(At(triangle, kFlagX0 + kFlagW / 4 - 6, 128), Hex(0x000000));
  EXPECT_EQ(At(triangle, kFlagX0 + kFlagW / 4 + 6, 128), kWhite);
}

TEST(Flag, BadEmblemObjectsAreRejected) {
  const auto flag_with = [](const char* emblem) {
    return json::parse(std::string(R"({"flag": {"stripes": ["#FFFFFF"], )") + emblem + "}}");
  };
  EXPECT_THAT(InvalidArgument(flag_with(R"("cross": {"color": "#000000", "size": 1})")),
              HasSubstr("picture: unknown field 'flag.cross.size'; valid: color, width, length"));
  EXPECT_THAT(InvalidArgument(flag_with(R"("disc": {"radius": 0.2})")),
              HasSubstr("picture: field 'flag.disc.color' is missing"));
  EXPECT_THAT(InvalidArgument(flag_with(R"("disc": {"color": "red"})")),
              HasSubstr("field 'flag.disc.color' must be a colour '#RRGGBB' (hex); got \"red\""));
  EXPECT_THAT(InvalidArgument(flag_with(R"("disc": {"color": "#000000", "radius": 0.6})")),
              HasSubstr("field 'flag.disc.radius' must be a number > 0 and <= 0.5; got 0.6"));
  EXPECT_THAT(InvalidArgument(flag_with(R"("nordic_cross": {"color": "#000000", "offset": 0})")),
              HasSubstr("field 'flag.nordic_cross.offset' must be a number > 0 and <= 1; got 0"));
  EXPECT_THAT(InvalidArgument(flag_with(R"("star": {"color": "#000000", "offset": "1/2"})")),
              HasSubstr("field 'flag.star.offset' must be a number > 0 and <= 1; got \"1/2\""));
  EXPECT_THAT(InvalidArgument(flag_with(R"("triangle": 3)")),
              HasSubstr("field 'flag.triangle' must be a colour '#RRGGBB' or an object with "
                        "fields color, depth; got 3"));
  EXPECT_THAT(InvalidArgument(flag_with(R"("aspect": 4)")),
              HasSubstr("field 'flag.aspect' must be a number > 0.5 and <= 3; got 4"));
}

TEST(Flag, DrawFlagChecksItsSpec) {
  EXPECT_THAT(ErrorOf<std::invalid_argument>([] { internal::DrawFlag({}, 64); }),
              HasSubstr("picture: flag has no stripes"));
  internal::FlagSpec spec;
  spec.stripes = {{0, 0, 0}, {255, 255, 255}};
  spec.weights = {1, 2, 3};
  EXPECT_THAT(ErrorOf<std::invalid_argument>([&] { internal::DrawFlag(spec, 64); }),
              HasSubstr("picture: flag has 3 weights for 2 stripes"));
}

// ---- Files --------------------------------------------------------------------------------

scenes::ImageRgb8 Solid(int w, int h, Rgb c) {
  scenes::ImageRgb8 image{w, h, {}};
  for (int i = 0; i < w * h; ++i) {
    for (int k = 0; k < 3; ++k) image.data.push_back(static_cast<std::uint8_t>(c[k]));
  }
  return image;
}

TEST(File, IsScaledKeepingItsAspectAndPaddedWithWhite) {
  const fs::path dir = TestDir();
  fs::create_directories(dir);
  const std::string path = (dir / "wide.png").string();
  scenes::WritePng(path, Solid(40, 20, {200, 30, 40}));
  const auto image = RenderPicture({{"file", path}}, 64);
  ASSERT_EQ(image.width, 64);
  ASSERT_EQ(image.height, 64);
  EXPECT_EQ(At(image, 32, 32), (Rgb{200, 30, 40}));
  EXPECT_EQ(At(image, 0, 16), (Rgb{200, 30, 40}));
  EXPECT_EQ(At(image, 63, 47), (Rgb{200, 30, 40}));
  EXPECT_EQ(At(image, 32, 15), kWhite);
  EXPECT_EQ(At(image, 32, 48), kWhite);
  // Shrinking works the same way.
  scenes::WritePng(path, Solid(300, 600, {10, 20, 30}));
  const auto tall = RenderPicture({{"file", path}}, 100);
  EXPECT_EQ(At(tall, 50, 0), (Rgb{10, 20, 30}));
  EXPECT_EQ(At(tall, 24, 50), kWhite);
  EXPECT_EQ(At(tall, 26, 50), (Rgb{10, 20, 30}));
}

TEST(File, MissingFileNamesThePath) {
  EXPECT_THAT(ErrorOf<std::runtime_error>([] {
                RenderPicture({{"file", "/nonexistent/picture.png"}}, 64);
              }),
              HasSubstr("'/nonexistent/picture.png'"));
  EXPECT_THAT(InvalidArgument({{"file", ""}}), HasSubstr("picture: field 'file' is empty"));
}

// ---- CachedPicture ------------------------------------------------------------------------

std::vector<std::string> FilesIn(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(CachedPicture, RendersOnceAt256AndReusesTheFile) {
  const fs::path dir = TestDir() / "cache" / "nested";
  const json source = {{"shape", "star"}, {"color", "#D02020"}};
  const std::string path = CachedPicture(source, dir.string());
  EXPECT_EQ(fs::path(path).parent_path(), dir);
  EXPECT_THAT(fs::path(path).filename().string(), MatchesRegex("shape-[0-9a-f]{16}\\.png"));
  EXPECT_TRUE(scenes::ReadImageRgb(path) == RenderPicture(source, 256));
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{fs::path(path).filename().string()});
  // A second call must not render again: replace the file and see it kept.
  const scenes::ImageRgb8 marker = Solid(16, 16, {1, 2, 3});
  scenes::WritePng(path, marker);
  const auto mtime = fs::last_write_time(path);
  EXPECT_EQ(CachedPicture(source, dir.string()), path);
  EXPECT_TRUE(scenes::ReadImageRgb(path) == marker);
  EXPECT_EQ(fs::last_write_time(path), mtime);
}

TEST(CachedPicture, NamesFollowKindAndSource) {
  const fs::path dir = TestDir();
  const std::string a = CachedPicture({{"emoji", "1F992"}}, dir.string());
  const std::string b = CachedPicture({{"emoji", "1F34E"}}, dir.string());
  const std::string c = CachedPicture(FrenchFlag(), dir.string());
  const std::string d = CachedPicture({{"text", "7"}}, dir.string());
  EXPECT_THAT(fs::path(a).filename().string(), MatchesRegex("emoji-[0-9a-f]{16}\\.png"));
  EXPECT_THAT(fs::path(c).filename().string(), MatchesRegex("flag-[0-9a-f]{16}\\.png"));
  EXPECT_THAT(fs::path(d).filename().string(), MatchesRegex("text-[0-9a-f]{16}\\.png"));
  EXPECT_NE(a, b);
  // Key order does not matter: the same source is the same file.
  EXPECT_EQ(CachedPicture(json::parse(R"({"color": "#D02020", "shape": "oval"})"), dir.string()),
            CachedPicture(json::parse(R"({"shape": "oval", "color": "#D02020"})"), dir.string()));
  EXPECT_EQ(FilesIn(dir).size(), 5u);
}

TEST(CachedPicture, ConcurrentWritersShareOneCompleteFile) {
  const fs::path dir = TestDir();
  const json source = {{"shape", "heart"}, {"color", "#D02020"}, {"outline", true}};
  std::vector<std::string> paths(4);
  std::vector<std::thread> threads;
  for (std::string& p : paths) {
    threads.emplace_back([&] { p = CachedPicture(source, dir.string()); });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& p : paths) EXPECT_EQ(p, paths[0]);
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{fs::path(paths[0]).filename().string()});
  EXPECT_TRUE(scenes::ReadImageRgb(paths[0]) == RenderPicture(source, 256));
}

TEST(CachedPicture, FileSourcesReturnTheirPath) {
  const fs::path dir = TestDir();
  fs::create_directories(dir);
  const std::string path = (dir / "given.png").string();
  scenes::WritePng(path, Solid(8, 8, {0, 0, 0}));
  EXPECT_EQ(CachedPicture({{"file", path}}, (dir / "cache").string()), path);
  EXPECT_FALSE(fs::exists(dir / "cache"));
  EXPECT_EQ(
      ErrorOf<std::runtime_error>([&] {
        CachedPicture({{"file", (dir / "missing.png").string()}}, dir.string());
      }),
      "picture: file '" + (dir / "missing.png").string() + "' does not exist or is not a file");
}

TEST(CachedPicture, InvalidSourcesAreRejectedBeforeWriting) {
  const fs::path dir = TestDir();
  EXPECT_THAT(ErrorOf<std::invalid_argument>([&] {
                CachedPicture({{"shape", "blob"}}, dir.string());
              }),
              HasSubstr("unknown shape 'blob'"));
  EXPECT_THAT(ErrorOf<std::invalid_argument>([&] {
                CachedPicture({{"emojii", "1F992"}}, dir.string());
              }),
              HasSubstr("unknown kind 'emojii'"));
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_THAT(ErrorOf<std::invalid_argument>([&] {
                CachedPicture({{"text", "7"}}, "");
              }),
              HasSubstr("picture: cache folder name is empty"));
}

TEST(CachedPicture, CacheFolderThatIsAFileIsReported) {
  const fs::path dir = TestDir();
  fs::create_directories(dir);
  const std::string file = (dir / "not_a_folder").string();
  scenes::WritePng(file, Solid(8, 8, {0, 0, 0}));
  EXPECT_THAT(ErrorOf<std::runtime_error>([&] {
                CachedPicture({{"text", "7"}}, file);
              }),
              HasSubstr("picture: cannot create cache folder '" + file + "'"));
}

}  // namespace
}  // namespace wiser::tasks
