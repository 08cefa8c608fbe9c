// The drawing layer behind pictures.h: shapes, flags and glyphs rasterised
// onto a white square card, with every parameter already validated into plain
// values. pictures.cc parses and checks the JSON PictureSource and calls these;
// tests call them directly where they need a font path of their own.
//
// All functions are pure (no state beyond reading font files), deterministic
// (same inputs and library versions => identical bytes) and thread-safe: each
// call opens its own FreeType library and face (and, for emoji sequences,
// HarfBuzz font and buffer). Cards are size_px x size_px RGB; callers check
// size_px (pictures.h allows 16..4096).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenes/image.h"

namespace wiser::tasks::internal {

struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  bool operator==(const Rgb&) const = default;
};

// A font file and the Debian package that installs it (named in errors).
struct FontFile {
  std::string path;
  std::string package;
};

FontFile EmojiFont();  // NotoColorEmoji.ttf, fonts-noto-color-emoji
FontFile TextFont();   // DejaVuSans-Bold.ttf, fonts-dejavu-core

// Shape names DrawShape accepts, in documentation order.
const std::vector<std::string>& ShapeNames();

// A filled shape (or, with `outline`, a stroke of 6 % of the card along the
// inside of its boundary) in `color`, about 80 % of the card, centred.
// Antialiased by drawing at up to 4x and averaging. Throws
// std::invalid_argument for a name not in ShapeNames(), listing them.
scenes::ImageRgb8 DrawShape(const std::string& name, Rgb color, bool outline, int size_px);

// A flag: stripes (top to bottom, or hoist to fly when vertical) with
// relative sizes, then optional emblems drawn in this order: cross, Nordic
// cross, hoist triangle, disc, star. Lengths are fractions of the flag height
// h unless noted (w = aspect h is the width); defaults in brackets:
//   cross: a plus through the centre, bars `width` thick [0.2]; arms `length`
//     from end to end [0: the full width and height, as England's];
//     Switzerland: 0.1875, 0.625;
//   nordic_cross: bars `width` thick [1/7]; the vertical bar centred at
//     `offset` x w from the hoist [1/3: square hoist fields on a 3:2 flag, as
//     Denmark's]; the horizontal bar centred; Sweden: 0.2, 0.375;
//   triangle: from the hoist edge to an apex at `depth` x w, mid-height [0.5,
//     Czechia];
//   disc, star (5-point, one point up): `radius` [0.3, Japan], centred at
//     `offset` x w from the hoist [0.5], mid-height.
// The flag is `aspect` : 1 (width : height) [1.5]: 86 % of the card wide when
// aspect >= 1.5, otherwise as high as a 3:2 flag that wide; centred on white,
// framed by a #888888 border of max(2, size_px / 128) px inside its edge.
// Callers check the ranges (pictures.cc); DrawFlag checks only the stripes.
struct FlagSpec {
  struct Cross {
    Rgb color;
    double width = 0.2;
    double length = 0;  // 0: full span
  };
  struct NordicCross {
    Rgb color;
    double width = 1.0 / 7.0;
    double offset = 1.0 / 3.0;
  };
  struct Triangle {
    Rgb color;
    double depth = 0.5;
  };
  struct Round {  // a disc or a star
    Rgb color;
    double radius = 0.3;
    double offset = 0.5;
  };

  std::vector<Rgb> stripes;  // at least one
  bool vertical = false;
  std::vector<double> weights;  // empty (equal) or one positive value per stripe
  double aspect = 1.5;
  std::optional<Cross> cross;
  std::optional<NordicCross> nordic_cross;
  std::optional<Triangle> triangle;
  std::optional<Round> disc;
  std::optional<Round> star;
};
scenes::ImageRgb8 DrawFlag(const FlagSpec& flag, int size_px);

// The colour emoji for one code point from `font` (a CBDT font such as
// NotoColorEmoji.ttf), its visible extent scaled to 80 % of the card and
// centred on white. Throws std::runtime_error naming the path and package if
// the font cannot be opened, std::invalid_argument
// "picture: emoji U+XXXX is not in <file> (<package>)" if it lacks the code
// point.
scenes::ImageRgb8 RenderEmoji(char32_t code_point, int size_px, const FontFile& font);

// The colour emoji for a sequence of code points (a flag's two regional
// indicators, a keycap, a skin tone, a ZWJ sequence, an FE0F variant): shaped
// with HarfBuzz on `font`, whose GSUB ligates it, dropping the default
// ignorables (ZWJ, variation selectors) that shaping leaves over; the one
// glyph this gives is drawn as RenderEmoji draws a code point's. pictures.cc
// calls it for two or more code points and RenderEmoji for one (for one code
// point both give the same bytes; tested). Throws what RenderEmoji throws for
// the font, and std::invalid_argument if `code_points` is empty, "picture:
// emoji sequence U+1F992 U+1F992 has no single glyph in <file> (<package>):
// ..." if shaping gives several glyphs, or "picture: emoji U+E000 U+FE0F is
// not in <file> (<package>)" if it gives the font's missing glyph.
scenes::ImageRgb8 RenderEmojiSequence(const std::u32string& code_points, int size_px,
                                      const FontFile& font);

// `lines` (code points, one entry per line, each centred) set in `font` with
// greyscale antialiasing, the ink scaled to fit 80 % of the card both ways
// and centred, in `color` on white. Throws std::runtime_error naming the path
// and package if the font cannot be opened, std::invalid_argument naming the
// code point if the font lacks one, or if the text has no visible ink.
scenes::ImageRgb8 RenderText(const std::vector<std::u32string>& lines, Rgb color, int size_px,
                             const FontFile& font);

// `image` scaled (aspect kept) so its larger side is size_px, centred on a
// white size_px card: box filter when shrinking, bilinear when enlarging.
scenes::ImageRgb8 FitOnCard(const scenes::ImageRgb8& image, int size_px);

}  // namespace wiser::tasks::internal
