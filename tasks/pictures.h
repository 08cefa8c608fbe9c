// Pictures for the WISER scenes, generated from Debian packages.
//
// A PictureSource (a small JSON object, see catalog.h) says how to make one:
//   {"emoji": "1F992"}                       a colour emoji (fonts-noto-color-emoji):
//   {"emoji": "1F1EB 1F1F7"}                 one code point in hex, or a sequence of
//                                            them separated by spaces (a flag, keycap,
//                                            skin tone, ZWJ sequence, FE0F variant)
//                                            that HarfBuzz shapes into one glyph
//   {"text": "7", "color": "#1A1A1A"}        text in DejaVu Sans Bold, fitted to the card
//   {"shape": "triangle", "color": "#D02020"} a filled shape
//   {"flag": {...}}                           a flag drawn from stripes / disc / cross
//   {"file": "/path/x.png"}                  an image file (asset packs), used as is
// Every picture is square RGB on a white background. Rendering is
// deterministic; CachedPicture stores PNGs under a cache folder named by a
// hash of the source, so a picture is drawn once. Functions are thread-safe
// (no shared state beyond the file system; FreeType faces and HarfBuzz
// fonts are per call).
#pragma once

#include <string>

#include "scenes/image.h"
#include "tasks/catalog.h"

namespace wiser::tasks {

// Renders `source` as a size_px x size_px RGB image on white. Throws
// std::invalid_argument naming the bad field and value (unknown kind, a code
// point the emoji font lacks, an emoji sequence it has no single glyph for, a
// bad colour, an unknown shape), and std::runtime_error if a font file is
// missing (naming the file and the Debian package that provides it).
scenes::ImageRgb8 RenderPicture(const PictureSource& source, int size_px = 256);

// The PNG file for `source`: for {"file": ...} the file itself (checked to
// exist); otherwise cache_dir/<kind>-<hash>.png, rendered and written
// atomically if not already there.
std::string CachedPicture(const PictureSource& source, const std::string& cache_dir);

// wiser's per-user cache folder: $XDG_CACHE_HOME/wiser if XDG_CACHE_HOME is
// set to an absolute path (the XDG base directory rule), else
// $HOME/.cache/wiser, else (no HOME) wiser-cache in the working directory.
// Pictures go to its pictures/ unless --picture-cache says otherwise: one
// cache for every folder a user runs wiser from.
std::string UserCacheDir();

// UserCacheDir() + "/pictures": the default of --picture-cache.
std::string DefaultPictureCache();

}  // namespace wiser::tasks
