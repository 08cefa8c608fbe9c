// Files compiled into the library: the web/ assets the site writer copies
// (style.css, sort.js, protocol.html) and reports/paper_reference.json, so
// that the `wiser` binary needs no source tree at run time. The table is
// generated at build time by embed_assets.cmake.
#pragma once

#include <string_view>
#include <vector>

namespace wiser::reports {

// The contents of the embedded file `name` (its base name). Throws
// std::invalid_argument naming the file and the valid names if unknown.
std::string_view EmbeddedAsset(std::string_view name);
std::vector<std::string_view> EmbeddedAssetNames();

}  // namespace wiser::reports
