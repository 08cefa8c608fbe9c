#include "tasks/pictures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <vector>

#include "common/file_io.h"
#include "common/text.h"
#include "tasks/picture_shapes.h"

namespace wiser::tasks {
namespace {

using internal::Rgb;

constexpr std::array<const char*, 5> kKinds = {"emoji", "text", "shape", "flag", "file"};
constexpr int kMinSizePx = 16;
constexpr int kMaxSizePx = 4096;
constexpr int kCachedSizePx = 256;
constexpr Rgb kDefaultInk{0x1A, 0x1A, 0x1A};
// Part of every cache file's hash: bump it whenever drawing changes, so old
// cached PNGs are not reused for the new look.
constexpr const char* kRendererVersion = "wiser-pictures-1";

using common::Join;

std::string ValidKinds() { return Join({kKinds.begin(), kKinds.end()}); }

// The fields each kind may carry besides its own key.
std::vector<std::string> FieldsOf(const std::string& kind) {
  if (kind == "text") return {"text", "color"};
  if (kind == "shape") return {"shape", "color", "outline"};
  return {kind};
}

bool IsKind(const std::string& key) {
  for (const char* k : kKinds) {
    if (key == k) return true;
  }
  return false;
}

// Everything RenderPicture needs, checked without touching fonts or files.
struct ParsedPicture {
  std::string kind;
  std::u32string code_points;         // emoji: one, or a sequence
  std::vector<std::u32string> lines;  // text
  Rgb color = kDefaultInk;            // text, shape
  std::string shape;                  // shape
  bool outline = false;               // shape
  internal::FlagSpec flag;            // flag
  std::string file;                   // file
};

std::string KindOf(const PictureSource& source) {
  if (!source.is_object()) {
    throw std::invalid_argument("picture: source must be a JSON object with one of the keys " +
                                ValidKinds() + "; got " + source.dump());
  }
  std::vector<std::string> kinds;
  for (const auto& item : source.items()) {
    if (IsKind(item.key())) kinds.push_back(item.key());
  }
  if (kinds.empty()) {
    for (const auto& item : source.items()) {
      if (item.key() != "color" && item.key() != "outline") {
        throw std::invalid_argument("picture: unknown kind '" + item.key() +
                                    "'; valid: " + ValidKinds());
      }
    }
    throw std::invalid_argument("picture: source " + source.dump() +
                                " names no kind; valid: " + ValidKinds());
  }
  if (kinds.size() > 1) {
    throw std::invalid_argument("picture: source " + source.dump() + " names several kinds (" +
                                Join(kinds) + "); give exactly one of: " + ValidKinds());
  }
  const std::vector<std::string> fields = FieldsOf(kinds[0]);
  for (const auto& item : source.items()) {
    if (std::find(fields.begin(), fields.end(), item.key()) == fields.end()) {
      throw std::invalid_argument("picture: unknown field '" + item.key() + "' in a " + kinds[0] +
                                  " picture; valid: " + Join(fields));
    }
  }
  return kinds[0];
}

const std::string& StringField(const nlohmann::json& value, const std::string& field) {
  if (!value.is_string()) {
    throw std::invalid_argument("picture: field '" + field + "' must be a string; got " +
                                value.dump());
  }
  return value.get_ref<const std::string&>();
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

Rgb ParseColor(const nlohmann::json& value, const std::string& field) {
  const auto bad = [&] {
    return std::invalid_argument("picture: field '" + field +
                                 "' must be a colour '#RRGGBB' (hex); got " + value.dump());
  };
  if (!value.is_string()) throw bad();
  const std::string& s = value.get_ref<const std::string&>();
  if (s.size() != 7 || s[0] != '#') throw bad();
  int v[6];
  for (int i = 0; i < 6; ++i) {
    v[i] = HexDigit(s[i + 1]);
    if (v[i] < 0) throw bad();
  }
  return {static_cast<std::uint8_t>(16 * v[0] + v[1]), static_cast<std::uint8_t>(16 * v[2] + v[3]),
          static_cast<std::uint8_t>(16 * v[4] + v[5])};
}

// One hex code point ("1F992", "U+1F992") of the emoji field `text`.
char32_t ParseCodePoint(const std::string& item, const std::string& text) {
  std::string hex = item;
  if (hex.size() >= 2 && (hex[0] == 'U' || hex[0] == 'u') && hex[1] == '+') hex = hex.substr(2);
  if (hex.find_first_of(",-_+") != std::string::npos) {
    throw std::invalid_argument("picture: emoji '" + text +
                                "' separates code points with something other than single "
                                "spaces; valid: hex code points separated by spaces, e.g. '1F992' "
                                "or '1F1EB 1F1F7' (a flag)");
  }
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument(
        "picture: emoji '" + text + "' " + (item == text ? "" : "has '" + item + "', which ") +
        why +
        "; valid: one code point in hex, e.g. '1F992' or 'U+1F992', or several separated by "
        "spaces, e.g. '1F1EB 1F1F7'");
  };
  if (hex.empty() || hex.size() > 6) throw bad("is not a hex code point");
  std::uint32_t cp = 0;
  for (const char c : hex) {
    const int d = HexDigit(c);
    if (d < 0) throw bad("is not a hex code point");
    cp = 16 * cp + static_cast<std::uint32_t>(d);
  }
  if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) throw bad("is not a Unicode scalar value");
  return static_cast<char32_t>(cp);
}

// The emoji field: one code point, or several separated by single spaces (a
// sequence: flag, keycap, skin tone, ZWJ sequence, FE0F variant).
std::u32string ParseEmoji(const std::string& text) {
  std::u32string code_points;
  size_t start = 0;
  while (true) {
    const size_t end = text.find(' ', start);
    const std::string item = text.substr(start, end == std::string::npos ? end : end - start);
    if (item.empty() && text.find(' ') != std::string::npos) {
      throw std::invalid_argument("picture: emoji '" + text +
                                  "' has an empty code point; valid: hex code points separated "
                                  "by single spaces, e.g. '1F1EB 1F1F7'");
    }
    code_points.push_back(ParseCodePoint(item, text));
    if (end == std::string::npos) return code_points;
    start = end + 1;
  }
}

// Strict UTF-8 (no overlong forms, surrogates or values above U+10FFFF),
// split into lines on '\n'.
std::vector<std::u32string> DecodeLines(const std::string& text) {
  std::vector<std::u32string> lines(1);
  size_t i = 0;
  while (i < text.size()) {
    const auto b0 = static_cast<unsigned char>(text[i]);
    int n = 0;
    char32_t cp = 0;
    if (b0 < 0x80) {
      cp = b0;
    } else if (b0 >= 0xC2 && b0 <= 0xDF) {
      n = 1, cp = b0 & 0x1F;
    } else if (b0 >= 0xE0 && b0 <= 0xEF) {
      n = 2, cp = b0 & 0x0F;
    } else if (b0 >= 0xF0 && b0 <= 0xF4) {
      n = 3, cp = b0 & 0x07;
    } else {
      n = -1;
    }
    bool ok = n >= 0;
    for (int k = 1; ok && k <= n; ++k) {
      const size_t at = i + static_cast<size_t>(k);
      const auto b = at < text.size() ? static_cast<unsigned char>(text[at]) : 0;
      ok = (b & 0xC0) == 0x80;
      cp = (cp << 6) | (b & 0x3F);
    }
    // Overlong forms, surrogates and values above U+10FFFF are not UTF-8.
    constexpr char32_t kMinForLength[4] = {0, 0x80, 0x800, 0x10000};
    if (ok && (cp < kMinForLength[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))) {
      ok = false;
    }
    if (!ok) {
      throw std::invalid_argument("picture: field 'text' is not valid UTF-8 at byte " +
                                  std::to_string(i));
    }
    if (cp == U'\n') {
      lines.emplace_back();
    } else {
      lines.back().push_back(cp);
    }
    i += static_cast<size_t>(n) + 1;
  }
  return lines;
}

// A number field in (low, high].
double ParseFraction(const nlohmann::json& value, const std::string& field, double low,
                     double high) {
  if (!value.is_number() || !(value.get<double>() > low && value.get<double>() <= high)) {
    char range[64];
    std::snprintf(range, sizeof range, "a number > %g and <= %g", low, high);
    throw std::invalid_argument("picture: field '" + field + "' must be " + range + "; got " +
                                value.dump());
  }
  return value.get<double>();
}

// A flag emblem: a colour, or an object {"color": ..., <number fields>} that
// sets some of the emblem's sizes (each in (0, high]).
struct SizeField {
  const char* name;
  double* value;
  double high;
};
Rgb ParseEmblem(const nlohmann::json& value, const std::string& field,
                const std::vector<SizeField>& sizes) {
  if (value.is_string()) return ParseColor(value, field);
  std::vector<std::string> names = {"color"};
  for (const SizeField& s : sizes) names.push_back(s.name);
  if (!value.is_object()) {
    throw std::invalid_argument("picture: field '" + field +
                                "' must be a colour '#RRGGBB' or an object with fields " +
                                Join(names) + "; got " + value.dump());
  }
  for (const auto& item : value.items()) {
    if (std::find(names.begin(), names.end(), item.key()) == names.end()) {
      throw std::invalid_argument("picture: unknown field '" + field + "." + item.key() +
                                  "'; valid: " + Join(names));
    }
  }
  if (!value.contains("color")) {
    throw std::invalid_argument("picture: field '" + field + ".color' is missing");
  }
  for (const SizeField& s : sizes) {
    if (value.contains(s.name)) {
      *s.value = ParseFraction(value[s.name], field + "." + s.name, 0, s.high);
    }
  }
  return ParseColor(value["color"], field + ".color");
}

internal::FlagSpec ParseFlag(const nlohmann::json& flag) {
  static const std::vector<std::string> kFields = {"stripes",  "direction", "weights",
                                                   "aspect",   "cross",     "nordic_cross",
                                                   "triangle", "disc",      "star"};
  if (!flag.is_object()) {
    throw std::invalid_argument("picture: field 'flag' must be an object with fields " +
                                Join(kFields) + "; got " + flag.dump());
  }
  for (const auto& item : flag.items()) {
    if (std::find(kFields.begin(), kFields.end(), item.key()) == kFields.end()) {
      throw std::invalid_argument("picture: unknown field 'flag." + item.key() +
                                  "'; valid: " + Join(kFields));
    }
  }
  internal::FlagSpec spec;
  if (!flag.contains("stripes") || !flag["stripes"].is_array() || flag["stripes"].empty()) {
    throw std::invalid_argument(
        "picture: field 'flag.stripes' must be a non-empty array of colours '#RRGGBB'; got " +
        (flag.contains("stripes") ? flag["stripes"].dump() : std::string("nothing")));
  }
  const nlohmann::json& stripes = flag["stripes"];
  for (size_t i = 0; i < stripes.size(); ++i) {
    spec.stripes.push_back(ParseColor(stripes[i], "flag.stripes[" + std::to_string(i) + "]"));
  }
  if (flag.contains("direction")) {
    const std::string& d = StringField(flag["direction"], "flag.direction");
    if (d != "horizontal" && d != "vertical") {
      throw std::invalid_argument("picture: field 'flag.direction' is '" + d +
                                  "'; valid: horizontal, vertical");
    }
    spec.vertical = d == "vertical";
  }
  if (flag.contains("weights")) {
    const nlohmann::json& w = flag["weights"];
    if (!w.is_array() || w.size() != stripes.size()) {
      throw std::invalid_argument("picture: field 'flag.weights' must be an array of " +
                                  std::to_string(stripes.size()) +
                                  " positive numbers, one per stripe; got " + w.dump());
    }
    for (size_t i = 0; i < w.size(); ++i) {
      if (!w[i].is_number() || !std::isfinite(w[i].get<double>()) || w[i].get<double>() <= 0) {
        throw std::invalid_argument("picture: field 'flag.weights[" + std::to_string(i) +
                                    "]' must be a positive number; got " + w[i].dump());
      }
      spec.weights.push_back(w[i].get<double>());
    }
  }
  if (flag.contains("aspect")) spec.aspect = ParseFraction(flag["aspect"], "flag.aspect", 0.5, 3);
  if (flag.contains("cross")) {
    internal::FlagSpec::Cross c;
    c.color = ParseEmblem(flag["cross"], "flag.cross",
                          {{"width", &c.width, 1}, {"length", &c.length, 1}});
    spec.cross = c;
  }
  if (flag.contains("nordic_cross")) {
    internal::FlagSpec::NordicCross c;
    c.color = ParseEmblem(flag["nordic_cross"], "flag.nordic_cross",
                          {{"width", &c.width, 1}, {"offset", &c.offset, 1}});
    spec.nordic_cross = c;
  }
  if (flag.contains("triangle")) {
    internal::FlagSpec::Triangle t;
    t.color = ParseEmblem(flag["triangle"], "flag.triangle", {{"depth", &t.depth, 1}});
    spec.triangle = t;
  }
  for (const char* name : {"disc", "star"}) {
    if (!flag.contains(name)) continue;
    internal::FlagSpec::Round r;
    r.color = ParseEmblem(flag[name], std::string("flag.") + name,
                          {{"radius", &r.radius, 0.5}, {"offset", &r.offset, 1}});
    (std::string(name) == "disc" ? spec.disc : spec.star) = r;
  }
  return spec;
}

ParsedPicture Parse(const PictureSource& source) {
  ParsedPicture p;
  p.kind = KindOf(source);
  const nlohmann::json& value = source[p.kind];
  if (source.contains("color")) p.color = ParseColor(source["color"], "color");
  if (p.kind == "emoji") {
    p.code_points = ParseEmoji(StringField(value, "emoji"));
  } else if (p.kind == "text") {
    const std::string& text = StringField(value, "text");
    if (text.empty()) throw std::invalid_argument("picture: field 'text' is empty");
    p.lines = DecodeLines(text);
  } else if (p.kind == "shape") {
    p.shape = StringField(value, "shape");
    const auto& names = internal::ShapeNames();
    if (std::find(names.begin(), names.end(), p.shape) == names.end()) {
      throw std::invalid_argument("picture: unknown shape '" + p.shape +
                                  "'; valid: " + Join(names));
    }
    if (source.contains("outline")) {
      if (!source["outline"].is_boolean()) {
        throw std::invalid_argument("picture: field 'outline' must be true or false; got " +
                                    source["outline"].dump());
      }
      p.outline = source["outline"].get<bool>();
    }
  } else if (p.kind == "flag") {
    p.flag = ParseFlag(value);
  } else {
    p.file = StringField(value, "file");
    if (p.file.empty()) throw std::invalid_argument("picture: field 'file' is empty");
  }
  return p;
}

scenes::ImageRgb8 Draw(const ParsedPicture& p, int size_px) {
  if (p.kind == "emoji") {
    // One code point keeps its own path (a cmap look-up, no shaping): its
    // pictures, and the cached PNGs, stay the bytes they were before sequences.
    if (p.code_points.size() == 1) {
      return internal::RenderEmoji(p.code_points[0], size_px, internal::EmojiFont());
    }
    return internal::RenderEmojiSequence(p.code_points, size_px, internal::EmojiFont());
  }
  if (p.kind == "text")
    return internal::RenderText(p.lines, p.color, size_px, internal::TextFont());
  if (p.kind == "shape") return internal::DrawShape(p.shape, p.color, p.outline, size_px);
  if (p.kind == "flag") return internal::DrawFlag(p.flag, size_px);
  return internal::FitOnCard(scenes::ReadImageRgb(p.file), size_px);
}

std::uint64_t Fnv1a64(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

scenes::ImageRgb8 RenderPicture(const PictureSource& source, int size_px) {
  if (size_px < kMinSizePx || size_px > kMaxSizePx) {
    throw std::invalid_argument("picture: size_px " + std::to_string(size_px) +
                                " is out of range; valid: " + std::to_string(kMinSizePx) + ".." +
                                std::to_string(kMaxSizePx));
  }
  return Draw(Parse(source), size_px);
}

std::string CachedPicture(const PictureSource& source, const std::string& cache_dir) {
  namespace fs = std::filesystem;
  const ParsedPicture p = Parse(source);
  if (p.kind == "file") {
    if (!fs::is_regular_file(p.file)) {
      throw std::runtime_error("picture: file '" + p.file + "' does not exist or is not a file");
    }
    return p.file;
  }
  if (cache_dir.empty()) throw std::invalid_argument("picture: cache folder name is empty");
  // dump() is canonical (keys sorted, no spaces), so equal sources share a file.
  const fs::path path =
      fs::path(cache_dir) /
      (p.kind + "-" + common::Hex64(Fnv1a64(source.dump() + "\n" + kRendererVersion)) + ".png");
  if (fs::is_regular_file(path)) return path.string();
  std::error_code ec;
  fs::create_directories(cache_dir, ec);
  if (ec || !fs::is_directory(cache_dir)) {
    throw std::runtime_error("picture: cannot create cache folder '" + cache_dir +
                             "': " + (ec ? ec.message() : "not a folder"));
  }
  const scenes::ImageRgb8 image = Draw(p, kCachedSizePx);
  // A temporary name of this process, thread and call, then a rename:
  // concurrent writers of the same picture never share a temporary file, and
  // readers only ever see a complete PNG.
  const std::string part = common::UniqueTemporaryPath(path.string());
  scenes::WritePng(part, image);
  common::CommitTemporaryFile(part, path.string());
  return path.string();
}

std::string UserCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg != nullptr && xdg[0] == '/') return std::string(xdg) + "/wiser";
  const char* home = std::getenv("HOME");
  if (home != nullptr && home[0] != '\0') return std::string(home) + "/.cache/wiser";
  return "wiser-cache";
}

std::string DefaultPictureCache() { return UserCacheDir() + "/pictures"; }

}  // namespace wiser::tasks
