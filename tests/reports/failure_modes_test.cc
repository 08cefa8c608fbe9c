#include "reports/failure_modes.h"

#include <gtest/gtest.h>

namespace wiser::reports {
namespace {

// Task index 4: target cube slot 1, target picture slot 1. A failure at rest:
// nothing moved, nothing held, never grasped.
EpisodeRecord Failure() {
  EpisodeRecord r;
  r.task_id = "test/animal/4";
  r.split = "test";
  r.category = "animal";
  r.index = 4;
  r.outcome = Outcome::kFailure;
  r.metrics.has_diagnostics = true;
  r.metrics.cubes_moved_m = {0.0002, 0.0002, 0.0002, 0.0002};
  r.metrics.cube_nearest_picture = 0;  // an untouched cube is nearest some picture
  return r;
}

TEST(FailureModeTest, SuccessIsNoFailure) {
  EpisodeRecord r = Failure();
  r.outcome = Outcome::kSuccess;
  r.metrics.success = true;
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kNone);
}

TEST(FailureModeTest, ErrorWinsOverEverything) {
  EpisodeRecord r = Failure();
  r.outcome = Outcome::kError;
  r.reason = "step_timeout";
  r.metrics.held_cube_end = 0;  // would be wrong cube
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kError);
}

TEST(FailureModeTest, UntouchedTargetTimesOutNotWrongPicture) {
  // The target never moved: its nearest picture says nothing about placing.
  EXPECT_EQ(ClassifyEpisode(Failure()), FailureMode::kTimedOut);
}

TEST(FailureModeTest, OtherCubeHeldAtTheEndIsWrongCube) {
  EpisodeRecord r = Failure();
  r.metrics.held_cube_end = 3;
  r.metrics.cubes_moved_m[1] = 0.2;  // the target moved too, to another picture
  r.metrics.cube_nearest_picture = 2;
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kWrongCube);
}

TEST(FailureModeTest, OtherCubeMovedBeyondTheThresholdIsWrongCube) {
  EpisodeRecord r = Failure();
  r.metrics.cubes_moved_m[2] = kMovedThresholdM + 0.001;
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kWrongCube);
  r.metrics.cubes_moved_m[2] = kMovedThresholdM - 0.001;  // a nudge is not a wrong pick
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kTimedOut);
}

TEST(FailureModeTest, TargetCarriedToAnotherPictureIsWrongPicture) {
  EpisodeRecord r = Failure();
  r.metrics.first_grasp_step = 46;
  r.metrics.held_cube_end = 1;
  r.metrics.cubes_moved_m[1] = 0.25;
  r.metrics.cube_nearest_picture = 2;
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kWrongPicture);
}

TEST(FailureModeTest, TargetAtTheRightPictureButNotPlacedTimesOut) {
  EpisodeRecord r = Failure();
  r.metrics.first_grasp_step = 46;
  r.metrics.held_cube_end = 1;  // still held, above the goal or off by 3 cm
  r.metrics.cubes_moved_m[1] = 0.2;
  r.metrics.cube_nearest_picture = 1;
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kTimedOut);
}

TEST(FailureModeTest, GraspedThenLostIsDropped) {
  EpisodeRecord r = Failure();
  r.metrics.first_grasp_step = 50;
  r.metrics.held_cube_end = -1;
  r.metrics.cubes_moved_m[1] = 0.01;  // fell back near its start
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kDropped);
  // Dropped onto another picture: wrong picture comes first.
  r.metrics.cubes_moved_m[1] = 0.2;
  r.metrics.cube_nearest_picture = 0;
  EXPECT_EQ(ClassifyEpisode(r), FailureMode::kWrongPicture);
}

TEST(FailureModeTest, NamesAreStable) {
  EXPECT_STREQ(FailureModeName(FailureMode::kWrongCube), "wrong_cube");
  EXPECT_STREQ(FailureModeName(FailureMode::kWrongPicture), "wrong_picture");
  EXPECT_STREQ(FailureModeName(FailureMode::kDropped), "dropped");
  EXPECT_STREQ(FailureModeName(FailureMode::kTimedOut), "timed_out");
  EXPECT_STREQ(FailureModeName(FailureMode::kError), "error");
  EXPECT_STREQ(FailureModeTitle(FailureMode::kWrongCube), "wrong cube");
}

}  // namespace
}  // namespace wiser::reports
