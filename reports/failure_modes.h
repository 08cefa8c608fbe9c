// Failure modes: why an episode did not succeed, as one label per episode.
//
// The modes are mutually exclusive and assigned in this fixed priority order
// (the first that applies wins); docs/reports.md states the same rules:
//   1. error          the outcome is error (harness or policy error; by reason code)
//   2. (none)         the outcome is success
//   3. wrong_cube     a non-target cube is held at the end, or a non-target cube
//                     moved more than kMovedThresholdM from its start
//   4. wrong_picture  the target cube moved more than kMovedThresholdM and ended
//                     nearest a picture other than the target picture
//   5. dropped        the target was grasped at some step (first_grasp_step >= 0)
//                     but is not held at the end
//   6. timed_out      everything else: the episode used its steps without
//                     placing the target (never grasped, or placed off the goal or
//                     still moving)
// Pure functions; safe from any thread.
#pragma once

#include <array>
#include <string>

#include "reports/run_data.h"

namespace wiser::reports {

// A cube counts as moved when its centre is this far from where it started
// (half a cube edge; resting cubes move by well under a millimetre).
inline constexpr double kMovedThresholdM = 0.02;

enum class FailureMode { kNone, kError, kWrongCube, kWrongPicture, kDropped, kTimedOut };

// The failure modes in priority order (kNone excluded).
inline constexpr std::array<FailureMode, 5> kFailureModes = {
    FailureMode::kWrongCube, FailureMode::kWrongPicture, FailureMode::kDropped,
    FailureMode::kTimedOut, FailureMode::kError};

const char* FailureModeName(FailureMode mode);  // "wrong_cube", ...; "none" for kNone
// A short human description for tables: "wrong cube", "timed out", ...
const char* FailureModeTitle(FailureMode mode);

FailureMode ClassifyEpisode(const EpisodeRecord& record);

}  // namespace wiser::reports
