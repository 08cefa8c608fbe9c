#include "tasks/picture_shapes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <ft2build.h>
#include FT_FREETYPE_H
#include <hb-ft.h>
#include <hb.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace wiser::tasks::internal {
namespace {

constexpr double kPi = std::numbers::pi;
// The share of the card a picture spans (its larger side).
constexpr double kFill = 0.8;
// Fixed-point bits for OpenCV's subpixel polygon filling.
constexpr int kShift = 8;

std::string Hex(char32_t code_point) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(code_point));
  return buf;
}

// Shapes and flags are drawn binary at `factor` x the card and averaged down
// (INTER_AREA over whole blocks is an exact box filter): 4x up to 1024 px,
// less above so a 4096 px card stays at 16 M samples.
int Supersample(int size_px) { return size_px <= 1024 ? 4 : size_px <= 2048 ? 2 : 1; }

// A polygon in card pixels: (0, 0) is the top-left corner of the card,
// pixel (i, j) covers [i, i+1) x [j, j+1), y points down.
using Poly = std::vector<cv::Point2d>;

std::vector<cv::Point> ToFixed(const Poly& poly, int factor) {
  std::vector<cv::Point> out;
  out.reserve(poly.size());
  const double one = 1 << kShift;
  for (const cv::Point2d& p : poly) {
    // OpenCV puts sample (i, j) at integer coordinates: card x maps to x f - 1/2.
    out.emplace_back(static_cast<int>(std::lround((p.x * factor - 0.5) * one)),
                     static_cast<int>(std::lround((p.y * factor - 0.5) * one)));
  }
  return out;
}

void Fill(cv::Mat& canvas, const Poly& poly, const cv::Scalar& value, int factor) {
  const std::vector<std::vector<cv::Point>> polys{ToFixed(poly, factor)};
  cv::fillPoly(canvas, polys, value, cv::LINE_8, kShift);
}

// Points (x, y) at angle t (radians, 0 = right, counter-clockwise as seen on
// screen, so y = -sin t) on an ellipse, from t0 to t1 in `n` steps.
Poly Arc(double cx, double cy, double rx, double ry, double t0, double t1, int n) {
  Poly p;
  p.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + (t1 - t0) * i / n;
    p.emplace_back(cx + rx * std::cos(t), cy - ry * std::sin(t));
  }
  return p;
}

Poly Ellipse(double cx, double cy, double rx, double ry) {
  Poly p = Arc(cx, cy, rx, ry, 0, 2 * kPi, 720);
  p.pop_back();  // the last point repeats the first
  return p;
}

// A regular polygon with n vertices, the first at `start_deg` clockwise from
// straight up.
Poly Regular(int n, double radius, double start_deg) {
  Poly p;
  for (int k = 0; k < n; ++k) {
    const double t = (start_deg + 360.0 * k / n) * kPi / 180.0;
    p.emplace_back(radius * std::sin(t), -radius * std::cos(t));
  }
  return p;
}

Poly Star(double outer_radius) {
  // A regular {5/2} star: inner radius = outer cos 72 deg / cos 36 deg.
  const double inner = outer_radius * std::cos(2 * kPi / 5) / std::cos(kPi / 5);
  Poly p;
  for (int k = 0; k < 10; ++k) {
    const double r = k % 2 == 0 ? outer_radius : inner;
    const double t = k * kPi / 5;
    p.emplace_back(r * std::sin(t), -r * std::cos(t));
  }
  return p;
}

// A shape in its own units: filled polygons, then holes cut back to white.
struct Geometry {
  std::vector<Poly> fills;
  std::vector<Poly> holes;
};

Geometry MakeShape(const std::string& name) {
  if (name == "circle" || name == "ring") {
    Geometry s{{Ellipse(0, 0, 1, 1)}, {}};
    if (name == "ring") s.holes.push_back(Ellipse(0, 0, 0.62, 0.62));
    return s;
  }
  if (name == "square") return {{{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}}, {}};
  if (name == "rectangle") return {{{{-1, -0.5}, {1, -0.5}, {1, 0.5}, {-1, 0.5}}}, {}};
  if (name == "oval") return {{Ellipse(0, 0, 1, 0.65)}, {}};
  if (name == "triangle") return {{Regular(3, 1, 0)}, {}};
  if (name == "pentagon") return {{Regular(5, 1, 0)}, {}};
  if (name == "hexagon") return {{Regular(6, 1, 0)}, {}};
  if (name == "octagon") return {{Regular(8, 1, 22.5)}, {}};
  if (name == "star") return {{Star(1)}, {}};
  if (name == "diamond") return {{{{0, -1}, {0.7, 0}, {0, 1}, {-0.7, 0}}}, {}};
  if (name == "cross") {
    const double a = 0.17;
    return {{{{-a, -0.5},
              {a, -0.5},
              {a, -a},
              {0.5, -a},
              {0.5, a},
              {a, a},
              {a, 0.5},
              {-a, 0.5},
              {-a, a},
              {-0.5, a},
              {-0.5, -a},
              {-a, -a}}},
            {}};
  }
  if (name == "arrow") {
    return {{{{0, -1},
              {0.75, -0.15},
              {0.28, -0.15},
              {0.28, 1},
              {-0.28, 1},
              {-0.28, -0.15},
              {-0.75, -0.15}}},
            {}};
  }
  if (name == "semicircle") {
    Poly p = Arc(0, 0, 1, 1, 0, kPi, 360);  // the upper half, flat side down
    return {{p}, {}};
  }
  if (name == "heart") {
    Poly p;
    for (int i = 0; i < 720; ++i) {
      const double t = 2 * kPi * i / 720;
      const double s = std::sin(t);
      p.emplace_back(16 * s * s * s, -(13 * std::cos(t) - 5 * std::cos(2 * t) -
                                       2 * std::cos(3 * t) - std::cos(4 * t)));
    }
    return {{p}, {}};
  }
  if (name == "crescent") {
    // A unit disc less a disc of radius r2 shifted right by d: the outer arc
    // runs round the left from one intersection to the other, the inner arc
    // comes back, so the moon opens to the right.
    const double r2 = 0.85, d = 0.45;
    const double xi = (1 - r2 * r2 + d * d) / (2 * d);
    const double yi = std::sqrt(1 - xi * xi);
    const double t_outer = std::atan2(yi, xi);
    const double t_inner = std::atan2(yi, xi - d);
    Poly p = Arc(0, 0, 1, 1, t_outer, 2 * kPi - t_outer, 720);
    const Poly inner = Arc(d, 0, r2, r2, 2 * kPi - t_inner, t_inner, 720);
    p.insert(p.end(), inner.begin() + 1, inner.end() - 1);
    return {{p}, {}};
  }
  std::string valid;
  for (const std::string& n : ShapeNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument("picture: unknown shape '" + name + "'; valid: " + valid);
}

// How much of the card each shape's larger side spans: squares and octagons
// a little less than round shapes so they look the same size.
double ShapeFill(const std::string& name) {
  if (name == "square") return 0.72;
  if (name == "octagon") return 0.78;
  return kFill;
}

// Scales and moves every polygon of `s` so that the fills' bounding box has
// its larger side = fill * size_px and is centred on the card.
void FitToCard(Geometry& s, double fill, int size_px) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Poly& p : s.fills) {
    for (const cv::Point2d& q : p) {
      x0 = std::min(x0, q.x), x1 = std::max(x1, q.x);
      y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
    }
  }
  const double scale = fill * size_px / std::max(x1 - x0, y1 - y0);
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), c = 0.5 * size_px;
  for (auto* polys : {&s.fills, &s.holes}) {
    for (Poly& p : *polys) {
      for (cv::Point2d& q : p) q = {c + (q.x - cx) * scale, c + (q.y - cy) * scale};
    }
  }
}

scenes::ImageRgb8 ToImage(const cv::Mat& rgb) {
  scenes::ImageRgb8 out{rgb.cols, rgb.rows, {}};
  out.data.resize(static_cast<size_t>(rgb.cols) * rgb.rows * 3);
  for (int r = 0; r < rgb.rows; ++r) {
    std::copy_n(rgb.ptr<std::uint8_t>(r), rgb.cols * 3, out.data.data() + r * rgb.cols * 3);
  }
  return out;
}

// `color` over white with coverage `alpha` (8-bit, the card's size).
scenes::ImageRgb8 Blend(const cv::Mat& alpha, Rgb color) {
  cv::Mat rgb(alpha.rows, alpha.cols, CV_8UC3);
  const int c[3] = {color.r, color.g, color.b};
  for (int r = 0; r < alpha.rows; ++r) {
    const auto* a = alpha.ptr<std::uint8_t>(r);
    auto* d = rgb.ptr<cv::Vec3b>(r);
    for (int x = 0; x < alpha.cols; ++x) {
      for (int k = 0; k < 3; ++k) {
        d[x][k] = static_cast<std::uint8_t>((255 * (255 - a[x]) + c[k] * a[x] + 127) / 255);
      }
    }
  }
  return ToImage(rgb);
}

// RAII for FreeType: one library and one face per call keeps calls independent
// across threads (FreeType objects are not shared).
struct FtFace {
  FT_Library library = nullptr;
  FT_Face face = nullptr;

  explicit FtFace(const FontFile& font) {
    if (!std::filesystem::is_regular_file(font.path)) {
      throw std::runtime_error("picture: font file '" + font.path +
                               "' is missing; install the Debian package " + font.package);
    }
    if (FT_Init_FreeType(&library) != 0) {
      throw std::runtime_error("picture: cannot initialise FreeType");
    }
    if (const FT_Error e = FT_New_Face(library, font.path.c_str(), 0, &face); e != 0) {
      FT_Done_FreeType(library);
      throw std::runtime_error("picture: cannot open font '" + font.path + "' (FreeType error " +
                               std::to_string(e) + "); reinstall the Debian package " +
                               font.package);
    }
  }
  ~FtFace() {
    FT_Done_Face(face);
    FT_Done_FreeType(library);
  }
  FtFace(const FtFace&) = delete;
  FtFace& operator=(const FtFace&) = delete;
};

std::string FileName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

// Places `image` (smaller than the card) centred on a white card.
cv::Mat CentreOnCard(const cv::Mat& image, int size_px, const cv::Scalar& background) {
  cv::Mat card(size_px, size_px, image.type(), background);
  const int x0 = (size_px - image.cols) / 2, y0 = (size_px - image.rows) / 2;
  image.copyTo(card(cv::Rect(x0, y0, image.cols, image.rows)));
  return card;
}

// Resizes to (w, h): box filter when shrinking, bilinear when enlarging
// (OpenCV's INTER_AREA enlarges nearly like nearest-neighbour: blocky).
cv::Mat Resize(const cv::Mat& src, int w, int h) {
  cv::Mat dst;
  const bool shrink = w <= src.cols && h <= src.rows;
  cv::resize(src, dst, cv::Size(w, h), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return dst;
}

// The colour bitmaps come in one strike (136 x 128 in Noto): it must be
// selected; FT_Set_Pixel_Sizes fails on a bitmap-only font.
void SelectColourStrike(FT_Face face, const FontFile& font) {
  if (face->num_fixed_sizes < 1 || FT_Select_Size(face, 0) != 0) {
    throw std::runtime_error("picture: font '" + font.path +
                             "' has no colour bitmap strike; reinstall " + font.package);
  }
}

// Glyph `index` of `face` (its colour strike selected) as the emoji card;
// `name` ("U+1F992", "U+1F1EB U+1F1F7") names it in errors.
scenes::ImageRgb8 DrawColourGlyph(FT_Face face, FT_UInt index, const std::string& name, int size_px,
                                  const FontFile& font) {
  if (FT_Load_Glyph(face, index, FT_LOAD_COLOR) != 0 ||
      face->glyph->bitmap.pixel_mode != FT_PIXEL_MODE_BGRA) {
    throw std::runtime_error("picture: cannot load emoji " + name + " as a colour bitmap from '" +
                             font.path + "'");
  }
  const FT_Bitmap& b = face->glyph->bitmap;
  // FreeType gives premultiplied BGRA; keep it premultiplied through the
  // resize so transparent pixels' colour does not bleed into the edges.
  cv::Mat bgra(static_cast<int>(b.rows), static_cast<int>(b.width), CV_8UC4);
  for (int r = 0; r < bgra.rows; ++r) {
    std::copy_n(b.buffer + r * b.pitch, b.width * 4, bgra.ptr<std::uint8_t>(r));
  }
  cv::Mat alpha;
  cv::extractChannel(bgra, alpha, 3);
  const cv::Rect ink = cv::boundingRect(alpha);
  if (ink.empty()) {
    throw std::invalid_argument("picture: emoji " + name + " in " + FileName(font.path) +
                                " has no visible pixels");
  }
  const double target = kFill * size_px;
  const double scale = target / std::max(ink.width, ink.height);
  const int w = std::max(1, static_cast<int>(std::lround(ink.width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(ink.height * scale)));
  const cv::Mat scaled = Resize(bgra(ink), w, h);
  // Un-premultiplying (C = P / a) and compositing on white (C a + 255 (1 - a))
  // together are P + 255 - a: done in one exact integer step.
  cv::Mat rgb(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r) {
    const auto* s = scaled.ptr<cv::Vec4b>(r);
    auto* d = rgb.ptr<cv::Vec3b>(r);
    for (int c = 0; c < w; ++c) {
      const int a = s[c][3];
      for (int k = 0; k < 3; ++k) {
        d[c][k] = static_cast<std::uint8_t>(std::min(255, s[c][2 - k] + 255 - a));
      }
    }
  }
  return ToImage(CentreOnCard(rgb, size_px, cv::Scalar(255, 255, 255)));
}

// The one glyph HarfBuzz shapes `code_points` into with `face` (its strike
// selected): the font's GSUB ligates flags, keycaps, skin tones and ZWJ
// sequences; variation selectors and joiners it leaves over are removed, so
// "2764 FE0F" is the heart. Throws std::invalid_argument if shaping gives
// several glyphs or the font's missing glyph.
FT_UInt ShapeToOneGlyph(FT_Face face, const std::u32string& code_points, const std::string& name,
                        const FontFile& font) {
  // hb_ft_font_create_referenced takes its own reference on the face; both
  // HarfBuzz objects are gone before the caller's FtFace closes the library.
  const std::unique_ptr<hb_font_t, decltype(&hb_font_destroy)> hb_font(
      hb_ft_font_create_referenced(face), &hb_font_destroy);
  const std::unique_ptr<hb_buffer_t, decltype(&hb_buffer_destroy)> buffer(hb_buffer_create(),
                                                                          &hb_buffer_destroy);
  static_assert(sizeof(char32_t) == sizeof(std::uint32_t));
  hb_buffer_add_utf32(buffer.get(), reinterpret_cast<const std::uint32_t*>(code_points.data()),
                      static_cast<int>(code_points.size()), 0,
                      static_cast<int>(code_points.size()));
  hb_buffer_guess_segment_properties(buffer.get());
  hb_buffer_set_flags(buffer.get(), HB_BUFFER_FLAG_REMOVE_DEFAULT_IGNORABLES);
  hb_shape(hb_font.get(), buffer.get(), nullptr, 0);
  if (!hb_buffer_allocation_successful(buffer.get())) {
    throw std::runtime_error("picture: HarfBuzz ran out of memory shaping emoji " + name);
  }
  unsigned int count = 0;
  const hb_glyph_info_t* glyphs = hb_buffer_get_glyph_infos(buffer.get(), &count);
  if (count != 1) {
    throw std::invalid_argument("picture: emoji sequence " + name + " has no single glyph in " +
                                FileName(font.path) + " (" + font.package + "): it shapes into " +
                                std::to_string(count) +
                                " glyphs; valid: a sequence the font draws as one emoji (a flag, "
                                "keycap, skin tone, ZWJ sequence or FE0F variant)");
  }
  if (glyphs[0].codepoint == 0) {
    throw std::invalid_argument("picture: emoji " + name + " is not in " + FileName(font.path) +
                                " (" + font.package + ")");
  }
  return glyphs[0].codepoint;
}

// One glyph's coverage bitmap at integer card position (x, y) of its top-left.
struct PlacedGlyph {
  int x = 0;
  int y = 0;
  cv::Mat coverage;
};

struct TextLayout {
  // Ink extent in pixels relative to the first line's baseline centre.
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  std::vector<PlacedGlyph> glyphs;  // only when rendered
};

// Sets `lines` at `pixel_size` px per em: lines one line height apart, each
// centred on x = 0; unhinted so that extents scale linearly with the size.
// Without `render`, only measures the ink from the outlines' metrics.
TextLayout LayOut(FT_Face face, const std::vector<std::vector<FT_UInt>>& lines, int pixel_size,
                  bool render) {
  if (FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixel_size)) != 0) {
    throw std::runtime_error("picture: FreeType cannot set pixel size " +
                             std::to_string(pixel_size));
  }
  const double line_height = face->size->metrics.height / 64.0;
  const FT_Int32 flags = FT_LOAD_NO_HINTING | (render ? FT_LOAD_RENDER : FT_LOAD_NO_BITMAP);
  TextLayout out;
  for (size_t i = 0; i < lines.size(); ++i) {
    const double baseline = line_height * static_cast<double>(i);
    // Pen positions in pixels: advances plus kerning, unrounded.
    std::vector<double> pen(lines[i].size() + 1, 0.0);
    for (size_t k = 0; k < lines[i].size(); ++k) {
      if (FT_Load_Glyph(face, lines[i][k], FT_LOAD_NO_HINTING | FT_LOAD_NO_BITMAP) != 0) {
        throw std::runtime_error("picture: FreeType cannot load glyph " +
                                 std::to_string(lines[i][k]));
      }
      double kern = 0;
      if (k + 1 < lines[i].size() && FT_HAS_KERNING(face)) {
        FT_Vector v;
        if (FT_Get_Kerning(face, lines[i][k], lines[i][k + 1], FT_KERNING_UNFITTED, &v) == 0) {
          kern = v.x / 64.0;
        }
      }
      pen[k + 1] = pen[k] + face->glyph->linearHoriAdvance / 65536.0 + kern;
    }
    const double left = -0.5 * pen.back();
    for (size_t k = 0; k < lines[i].size(); ++k) {
      const double x = left + pen[k];
      const double x_floor = std::floor(x);
      // Subpixel placement: FreeType shifts the outline by the fraction.
      FT_Vector delta{static_cast<FT_Pos>(std::lround((x - x_floor) * 64)), 0};
      FT_Set_Transform(face, nullptr, render ? &delta : nullptr);
      if (FT_Load_Glyph(face, lines[i][k], flags) != 0) {
        throw std::runtime_error("picture: FreeType cannot load glyph " +
                                 std::to_string(lines[i][k]));
      }
      const FT_GlyphSlot g = face->glyph;
      if (!render) {
        const FT_Glyph_Metrics& m = g->metrics;
        if (m.width == 0 || m.height == 0) continue;
        out.x0 = std::min(out.x0, x + m.horiBearingX / 64.0);
        out.x1 = std::max(out.x1, x + (m.horiBearingX + m.width) / 64.0);
        out.y0 = std::min(out.y0, baseline - m.horiBearingY / 64.0);
        out.y1 = std::max(out.y1, baseline - (m.horiBearingY - m.height) / 64.0);
        continue;
      }
      const FT_Bitmap& b = g->bitmap;
      if (b.width == 0 || b.rows == 0) continue;
      if (b.pixel_mode != FT_PIXEL_MODE_GRAY) {
        throw std::runtime_error("picture: FreeType rendered glyph " + std::to_string(lines[i][k]) +
                                 " in an unexpected pixel mode");
      }
      PlacedGlyph pg;
      pg.x = static_cast<int>(x_floor) + g->bitmap_left;
      pg.y = static_cast<int>(std::lround(baseline)) - g->bitmap_top;
      pg.coverage.create(static_cast<int>(b.rows), static_cast<int>(b.width), CV_8U);
      for (int r = 0; r < pg.coverage.rows; ++r) {
        std::copy_n(b.buffer + r * b.pitch, b.width, pg.coverage.ptr<std::uint8_t>(r));
      }
      out.x0 = std::min<double>(out.x0, pg.x);
      out.y0 = std::min<double>(out.y0, pg.y);
      out.x1 = std::max<double>(out.x1, pg.x + pg.coverage.cols);
      out.y1 = std::max<double>(out.y1, pg.y + pg.coverage.rows);
      out.glyphs.push_back(std::move(pg));
    }
  }
  FT_Set_Transform(face, nullptr, nullptr);
  return out;
}

}  // namespace

FontFile EmojiFont() {
  return {"/usr/share/fonts/truetype/noto/NotoColorEmoji.ttf", "fonts-noto-color-emoji"};
}

FontFile TextFont() {
  return {"/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf", "fonts-dejavu-core"};
}

const std::vector<std::string>& ShapeNames() {
  static const std::vector<std::string> kNames = {
      "circle", "square",   "triangle", "star", "hexagon",    "pentagon", "diamond",   "heart",
      "cross",  "crescent", "arrow",    "ring", "semicircle", "octagon",  "rectangle", "oval"};
  return kNames;
}

scenes::ImageRgb8 DrawShape(const std::string& name, Rgb color, bool outline, int size_px) {
  Geometry shape = MakeShape(name);
  FitToCard(shape, ShapeFill(name), size_px);
  const int f = Supersample(size_px);
  cv::Mat mask(size_px * f, size_px * f, CV_8U, cv::Scalar(0));
  for (const Poly& p : shape.fills) Fill(mask, p, cv::Scalar(255), f);
  for (const Poly& p : shape.holes) Fill(mask, p, cv::Scalar(0), f);
  if (outline) {
    // Keep the band within 6 % of the card of the boundary, inside the shape.
    cv::Mat distance;
    cv::distanceTransform(mask, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    const float stroke = static_cast<float>(0.06 * size_px * f);
    for (int r = 0; r < mask.rows; ++r) {
      auto* m = mask.ptr<std::uint8_t>(r);
      const auto* d = distance.ptr<float>(r);
      for (int c = 0; c < mask.cols; ++c) {
        if (d[c] > stroke) m[c] = 0;
      }
    }
  }
  cv::Mat alpha;
  cv::resize(mask, alpha, cv::Size(size_px, size_px), 0, 0, cv::INTER_AREA);
  return Blend(alpha, color);
}

scenes::ImageRgb8 DrawFlag(const FlagSpec& flag, int size_px) {
  if (flag.stripes.empty()) throw std::invalid_argument("picture: flag has no stripes");
  if (!flag.weights.empty() && flag.weights.size() != flag.stripes.size()) {
    throw std::invalid_argument("picture: flag has " + std::to_string(flag.weights.size()) +
                                " weights for " + std::to_string(flag.stripes.size()) + " stripes");
  }
  // A 3:2 flag spans 86 % of the card's width; narrower ones are as high.
  const double width_px = 0.86 * size_px * std::min(1.0, flag.aspect / 1.5);
  const int w = std::max(1, static_cast<int>(std::lround(width_px)));
  const int h = std::max(1, static_cast<int>(std::lround(width_px / flag.aspect)));
  const int f = Supersample(size_px);
  const auto scalar = [](Rgb c) { return cv::Scalar(c.r, c.g, c.b); };
  cv::Mat big(h * f, w * f, CV_8UC3, cv::Scalar(255, 255, 255));

  // Stripes on whole samples: cumulative weights, rounded.
  std::vector<double> weights = flag.weights;
  if (weights.empty()) weights.assign(flag.stripes.size(), 1.0);
  double total = 0;
  for (double x : weights) total += x;
  const int length = flag.vertical ? big.cols : big.rows;
  double sum = 0;
  int begin = 0;
  for (size_t i = 0; i < flag.stripes.size(); ++i) {
    sum += weights[i];
    const int end =
        i + 1 == flag.stripes.size() ? length : static_cast<int>(std::lround(length * sum / total));
    if (end > begin) {
      const cv::Rect r = flag.vertical ? cv::Rect(begin, 0, end - begin, big.rows)
                                       : cv::Rect(0, begin, big.cols, end - begin);
      big(r).setTo(scalar(flag.stripes[i]));
    }
    begin = std::max(begin, end);
  }

  // Emblems in flag pixels (x from the hoist, y down).
  const double W = w, H = h;
  const auto rect = [](double x0, double y0, double x1, double y1) {
    return Poly{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  };
  if (const auto& c = flag.cross) {
    const double t = c->width * H / 2;
    const double half_x = c->length > 0 ? c->length * H / 2 : W;
    const double half_y = c->length > 0 ? c->length * H / 2 : H;
    Fill(big, rect(W / 2 - half_x, H / 2 - t, W / 2 + half_x, H / 2 + t), scalar(c->color), f);
    Fill(big, rect(W / 2 - t, H / 2 - half_y, W / 2 + t, H / 2 + half_y), scalar(c->color), f);
  }
  if (const auto& c = flag.nordic_cross) {
    const double t = c->width * H / 2, x = c->offset * W;
    Fill(big, rect(0, H / 2 - t, W, H / 2 + t), scalar(c->color), f);
    Fill(big, rect(x - t, 0, x + t, H), scalar(c->color), f);
  }
  if (const auto& t = flag.triangle) {
    Fill(big, {{0, 0}, {t->depth * W, H / 2}, {0, H}}, scalar(t->color), f);
  }
  if (const auto& d = flag.disc) {
    Fill(big, Ellipse(d->offset * W, H / 2, d->radius * H, d->radius * H), scalar(d->color), f);
  }
  if (const auto& s = flag.star) {
    Poly star = Star(s->radius * H);
    for (cv::Point2d& p : star) p += cv::Point2d(s->offset * W, H / 2);
    Fill(big, star, scalar(s->color), f);
  }

  cv::Mat small;
  cv::resize(big, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  // A grey frame keeps white stripes visible against the white card.
  const int border = std::max(2, static_cast<int>(std::lround(size_px / 128.0)));
  cv::rectangle(small, cv::Rect(0, 0, w, h), cv::Scalar(0x88, 0x88, 0x88), 1);
  for (int i = 1; i < border; ++i) {
    cv::rectangle(small, cv::Rect(i, i, w - 2 * i, h - 2 * i), cv::Scalar(0x88, 0x88, 0x88), 1);
  }
  return ToImage(CentreOnCard(small, size_px, cv::Scalar(255, 255, 255)));
}

scenes::ImageRgb8 RenderEmoji(char32_t code_point, int size_px, const FontFile& font) {
  FtFace ft(font);
  SelectColourStrike(ft.face, font);
  const FT_UInt index = FT_Get_Char_Index(ft.face, code_point);
  if (index == 0) {
    throw std::invalid_argument("picture: emoji " + Hex(code_point) + " is not in " +
                                FileName(font.path) + " (" + font.package + ")");
  }
  return DrawColourGlyph(ft.face, index, Hex(code_point), size_px, font);
}

scenes::ImageRgb8 RenderEmojiSequence(const std::u32string& code_points, int size_px,
                                      const FontFile& font) {
  if (code_points.empty()) {
    throw std::invalid_argument("picture: emoji sequence is empty; valid: one or more code points");
  }
  FtFace ft(font);
  SelectColourStrike(ft.face, font);
  std::string name;
  for (const char32_t cp : code_points) name += (name.empty() ? "" : " ") + Hex(cp);
  const FT_UInt index = ShapeToOneGlyph(ft.face, code_points, name, font);
  return DrawColourGlyph(ft.face, index, name, size_px, font);
}

scenes::ImageRgb8 RenderText(const std::vector<std::u32string>& lines, Rgb color, int size_px,
                             const FontFile& font) {
  FtFace ft(font);
  std::vector<std::vector<FT_UInt>> indices;
  for (const std::u32string& line : lines) {
    indices.emplace_back();
    for (const char32_t cp : line) {
      const FT_UInt index = FT_Get_Char_Index(ft.face, cp);
      if (index == 0) {
        throw std::invalid_argument("picture: text character " + Hex(cp) + " is not in " +
                                    FileName(font.path) + " (" + font.package + ")");
      }
      indices.back().push_back(index);
    }
  }
  // Measure at a reference size, then render at the size that fits.
  constexpr int kReference = 256;
  const TextLayout probe = LayOut(ft.face, indices, kReference, false);
  if (probe.x1 <= probe.x0 || probe.y1 <= probe.y0) {
    throw std::invalid_argument("picture: text has no visible characters");
  }
  const int target = static_cast<int>(kFill * size_px);
  const double scale = std::min(target / (probe.x1 - probe.x0), target / (probe.y1 - probe.y0));
  const int pixel_size = std::clamp(static_cast<int>(kReference * scale), 1, 16384);
  const TextLayout layout = LayOut(ft.face, indices, pixel_size, true);
  if (layout.glyphs.empty()) throw std::invalid_argument("picture: text has no visible characters");

  const int ox = static_cast<int>(layout.x0), oy = static_cast<int>(layout.y0);
  cv::Mat coverage(static_cast<int>(layout.y1) - oy, static_cast<int>(layout.x1) - ox, CV_8U,
                   cv::Scalar(0));
  for (const PlacedGlyph& g : layout.glyphs) {
    cv::Mat roi = coverage(cv::Rect(g.x - ox, g.y - oy, g.coverage.cols, g.coverage.rows));
    cv::max(roi, g.coverage, roi);  // overlapping glyphs (kerning) keep the darker ink
  }
  const cv::Rect ink = cv::boundingRect(coverage);
  if (ink.empty()) throw std::invalid_argument("picture: text has no visible characters");
  cv::Mat fitted = coverage(ink).clone();
  if (fitted.cols > target || fitted.rows > target) {
    // Rendering rounds glyph edges outwards: shrink the last pixel or two.
    const double s = std::min(static_cast<double>(target) / fitted.cols,
                              static_cast<double>(target) / fitted.rows);
    fitted = Resize(fitted, std::max(1, static_cast<int>(fitted.cols * s)),
                    std::max(1, static_cast<int>(fitted.rows * s)));
  }
  return Blend(CentreOnCard(fitted, size_px, cv::Scalar(0)), color);
}

scenes::ImageRgb8 FitOnCard(const scenes::ImageRgb8& image, int size_px) {
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::invalid_argument("picture: image to fit is empty or malformed");
  }
  const cv::Mat rgb(image.height, image.width, CV_8UC3,
                    const_cast<std::uint8_t*>(image.data.data()));
  const double scale = static_cast<double>(size_px) / std::max(image.width, image.height);
  const int w = std::clamp(static_cast<int>(std::lround(image.width * scale)), 1, size_px);
  const int h = std::clamp(static_cast<int>(std::lround(image.height * scale)), 1, size_px);
  return ToImage(CentreOnCard(Resize(rgb, w, h), size_px, cv::Scalar(255, 255, 255)));
}

}  // namespace wiser::tasks::internal
