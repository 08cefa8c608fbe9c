// The static HTML site: works from file:// with no server and no network
// (no fonts, scripts or styles from elsewhere).
//
//   OUT/index.html              the leaderboard (ranked, unranked, not included)
//                               and the seed paper's reference table
//   OUT/protocol.html           the evaluation protocol (web/protocol.html)
//   OUT/style.css, OUT/sort.js  from web/ (sort.js: click a header to sort)
//   OUT/leaderboard.json        LeaderboardJson
//   OUT/runs/<slug>/index.html  one page per readable run: Table-1 block,
//                               per-category chart (inline SVG), breakdowns,
//                               and the per-task grid
//   OUT/runs/<slug>/frames/, videos/   the run's media, hard-linked or copied
//                               (so the site stays valid when moved, and links
//                               resolve from file://)
//
// The pages hold no clock: the same runs give the same bytes.
#pragma once

#include <string>

#include "reports/leaderboard.h"

namespace wiser::reports {

struct SiteOptions {
  std::string out_dir;
  std::string title = "WISER leaderboard";
  // Shown in the page footers, e.g. "wiser 0.1.0 (git 1234abcd)".
  std::string generator = "wiser";
  bool copy_media = true;  // false: pages link no media
};

// Writes the site. Throws std::runtime_error for files that cannot be written.
void WriteSite(const Leaderboard& board, const PaperReference& reference,
               const SiteOptions& options);

// The folder name a run gets under OUT/runs/: its folder name with anything
// outside [A-Za-z0-9._-] replaced by '_' (never empty, never "." or "..").
std::string RunSlug(const std::string& name);

// Escapes text for HTML element content and attribute values.
std::string HtmlEscape(const std::string& text);

}  // namespace wiser::reports
