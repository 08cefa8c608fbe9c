#include "reports/failure_modes.h"

namespace wiser::reports {

const char* FailureModeName(FailureMode mode) {
  switch (mode) {
    case FailureMode::kNone:
      return "none";
    case FailureMode::kError:
      return "error";
    case FailureMode::kWrongCube:
      return "wrong_cube";
    case FailureMode::kWrongPicture:
      return "wrong_picture";
    case FailureMode::kDropped:
      return "dropped";
    case FailureMode::kTimedOut:
      return "timed_out";
  }
  return "?";
}

const char* FailureModeTitle(FailureMode mode) {
  switch (mode) {
    case FailureMode::kNone:
      return "success";
    case FailureMode::kError:
      return "error";
    case FailureMode::kWrongCube:
      return "wrong cube";
    case FailureMode::kWrongPicture:
      return "wrong picture";
    case FailureMode::kDropped:
      return "dropped";
    case FailureMode::kTimedOut:
      return "timed out";
  }
  return "?";
}

FailureMode ClassifyEpisode(const EpisodeRecord& r) {
  if (r.outcome == Outcome::kError) return FailureMode::kError;
  if (r.outcome == Outcome::kSuccess) return FailureMode::kNone;
  const int target = r.cube_slot();
  const runs::RecordMetrics& m = r.metrics;
  if (m.held_cube_end >= 0 && m.held_cube_end != target) return FailureMode::kWrongCube;
  for (int slot = 0; slot < static_cast<int>(m.cubes_moved_m.size()); ++slot) {
    if (slot != target && m.cubes_moved_m[slot] > kMovedThresholdM) return FailureMode::kWrongCube;
  }
  if (m.cubes_moved_m[target] > kMovedThresholdM && m.cube_nearest_picture >= 0 &&
      m.cube_nearest_picture != r.picture_slot()) {
    return FailureMode::kWrongPicture;
  }
  if (m.first_grasp_step >= 0 && m.held_cube_end != target) return FailureMode::kDropped;
  return FailureMode::kTimedOut;
}

}  // namespace wiser::reports
