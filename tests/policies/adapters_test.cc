// The input/output adapters: presets and their resolution, the square
// images, the gripper signs, and the observation maps and replies in each
// family's keys.
#include "policies/adapters.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>

#include "policies/openpi_messages.h"
#include "policies/transport/ndarray.h"
#include "scenes/layout.h"

namespace wiser::policies {
namespace {

using transport::Value;

scenes::ImageRgb8 Filled(int width, int height, std::uint8_t value) {
  scenes::ImageRgb8 image;
  image.width = width;
  image.height = height;
  image.data.assign(static_cast<size_t>(width) * height * 3, value);
  return image;
}

std::vector<float> Floats(const Value& array) {
  const transport::NdArray a = transport::DecodeNdArray(array);
  EXPECT_EQ(a.dtype, "<f4");
  std::vector<float> out(a.data.size() / 4);
  std::memcpy(out.data(), a.data.data(), a.data.size());
  return out;
}

std::vector<std::int64_t> Shape(const Value& array) {
  return transport::DecodeNdArray(array).shape;
}

TEST(Adapter, PresetsAndResolution) {
  EXPECT_TRUE(AdapterPreset("wiser", "x").IsIdentity());
  const Adapter droid = AdapterPreset("droid", "x");
  EXPECT_EQ(droid.keys, ObservationKeys::kDroid);
  EXPECT_EQ(droid.image_size, 224);
  EXPECT_EQ(droid.gripper, GripperConvention::kClosedFraction);
  EXPECT_EQ(AdapterPreset("libero", "x").gripper, GripperConvention::kClosePositive);
  EXPECT_THAT([] { AdapterPreset("DROID", "--adapter"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  "--adapter: unknown name 'DROID'; valid: wiser, droid, libero"));

  // Flags win field by field; unset fields come from the preset.
  AdapterChoice metadata, flags;
  metadata.preset = "libero";
  metadata.image_size = 256;
  EXPECT_EQ(ResolveAdapter(metadata, flags).image_size, 256);
  EXPECT_EQ(ResolveAdapter(metadata, flags).keys, ObservationKeys::kLibero);
  flags.preset = "droid";
  EXPECT_EQ(ResolveAdapter(metadata, flags).keys, ObservationKeys::kDroid);
  EXPECT_EQ(ResolveAdapter(metadata, flags).image_size, 256);  // the metadata's field stays
  flags.image_size = 0;
  flags.gripper = GripperConvention::kOpenPositive;
  const Adapter a = ResolveAdapter(metadata, flags);
  EXPECT_EQ(a.image_size, 0);
  EXPECT_EQ(a.gripper, GripperConvention::kOpenPositive);
  EXPECT_EQ(
      flags.ToJson(),
      nlohmann::json({{"adapter", "droid"}, {"image_size", 0}, {"gripper", "open_positive"}}));
  EXPECT_EQ(Adapter::FromJson(droid.ToJson()), droid);
  EXPECT_THROW(Adapter::FromJson({{"keys", "droid"}, {"image_size", -1}, {"gripper", "x"}}),
               std::invalid_argument);
  EXPECT_EQ(droid.Describe(), "droid keys, 224x224 padded, gripper 0 open / 1 closed");
  EXPECT_EQ(Adapter{}.Describe(), "wiser");
}

TEST(Adapter, ResizeWithPadKeepsTheAspectCentredOnBlack) {
  const scenes::ImageRgb8 main = Filled(448, 224, 200);
  const scenes::ImageRgb8 square = ResizeWithPad(main, 224);
  ASSERT_EQ(square.width, 224);
  ASSERT_EQ(square.height, 224);
  const auto at = [&](int x, int y) { return square.data[(static_cast<size_t>(y) * 224 + x) * 3]; };
  // 448 x 224 scales to 224 x 112, padded by 56 rows above and below.
  EXPECT_EQ(at(0, 0), 0);
  EXPECT_EQ(at(112, 55), 0);
  EXPECT_EQ(at(112, 56), 200);
  EXPECT_EQ(at(0, 167), 200);
  EXPECT_EQ(at(223, 168), 0);
  // A square image of the size is passed through; a small one is scaled up.
  const scenes::ImageRgb8 wrist = Filled(224, 224, 7);
  EXPECT_EQ(ResizeWithPad(wrist, 224), wrist);
  const scenes::ImageRgb8 up = ResizeWithPad(Filled(128, 128, 9), 224);
  EXPECT_EQ(up, Filled(224, 224, 9));
}

TEST(Adapter, GripperSigns) {
  EXPECT_EQ(GripperToWiser(0.3, GripperConvention::kOpenPositive), 0.3);
  EXPECT_EQ(GripperToWiser(1.0, GripperConvention::kClosePositive), -1.0);   // LIBERO closed
  EXPECT_EQ(GripperToWiser(-1.0, GripperConvention::kClosePositive), 1.0);   // LIBERO open
  EXPECT_EQ(GripperToWiser(0.0, GripperConvention::kClosedFraction), 1.0);   // DROID open
  EXPECT_EQ(GripperToWiser(1.0, GripperConvention::kClosedFraction), -1.0);  // DROID closed
  EXPECT_EQ(DroidGripperPosition(scenes::kFingerTargetOpen), 0.0);
  EXPECT_EQ(DroidGripperPosition(0.0), 1.0);
  EXPECT_EQ(DroidGripperPosition(0.02), 0.5);
}

class AdapterMessages : public ::testing::Test {
 protected:
  void SetUp() override {
    task_.instruction = "Pick up the red cube.";
    context_.task = &task_;
    observation_.episode = &context_;
    observation_.main_rgb = Filled(448, 224, 100);
    observation_.wrist_rgb = Filled(128, 128, 50);
    observation_.joint_positions = scenes::JointVector(scenes::kResetJoints);
    observation_.joint_positions[7] = 0.01;
    observation_.joint_positions[8] = 0.01;
    observation_.X_WTcp.translation() = scenes::kRobotBase + Eigen::Vector3d(0.3, 0.1, 0.4);
  }
  Value Encode(const std::string& preset) {
    PolicyInfo info;
    info.adapter = AdapterPreset(preset, "test");
    return EncodeObservation(observation_, info);
  }
  tasks::Task task_;
  EpisodeContext context_;
  Observation observation_;
};

TEST_F(AdapterMessages, WiserKeysAreUnchanged) {
  const Value m = Encode("wiser");
  ASSERT_NE(m.Find("observation/image"), nullptr);
  EXPECT_EQ(Shape(*m.Find("observation/image")), (std::vector<std::int64_t>{224, 448, 3}));
  EXPECT_EQ(Shape(*m.Find("observation/wrist_image")), (std::vector<std::int64_t>{128, 128, 3}));
  EXPECT_EQ(Floats(*m.Find("observation/state")).size(), 9u);
  EXPECT_EQ(m.Find("observation/exterior_image_1_left"), nullptr);
}

TEST_F(AdapterMessages, DroidKeysAndSquareImages) {
  const Value m = Encode("droid");
  EXPECT_EQ(m.Find("observation/image"), nullptr);
  EXPECT_EQ(m.Find("observation/state"), nullptr);
  ASSERT_NE(m.Find("observation/exterior_image_1_left"), nullptr);
  EXPECT_EQ(Shape(*m.Find("observation/exterior_image_1_left")),
            (std::vector<std::int64_t>{224, 224, 3}));
  EXPECT_EQ(Shape(*m.Find("observation/wrist_image_left")),
            (std::vector<std::int64_t>{224, 224, 3}));
  const std::vector<float> joints = Floats(*m.Find("observation/joint_position"));
  ASSERT_EQ(joints.size(), 7u);
  EXPECT_FLOAT_EQ(joints[3], static_cast<float>(scenes::kResetJoints[3]));
  const std::vector<float> gripper = Floats(*m.Find("observation/gripper_position"));
  ASSERT_EQ(gripper.size(), 1u);
  EXPECT_FLOAT_EQ(gripper[0], 0.75f);  // 0.01 m of 0.04 m open
  EXPECT_EQ(m.Find("prompt")->as_str(), "Pick up the red cube.");
}

TEST_F(AdapterMessages, LiberoEndEffectorState) {
  observation_.X_WTcp.linear() =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Value m = Encode("libero");
  const std::vector<float> state = Floats(*m.Find("observation/state"));
  ASSERT_EQ(state.size(), 8u);
  EXPECT_FLOAT_EQ(state[0], 0.3f);
  EXPECT_FLOAT_EQ(state[1], 0.1f);
  EXPECT_FLOAT_EQ(state[2], 0.4f);
  EXPECT_NEAR(state[3], 0.0, 1e-6);
  EXPECT_NEAR(state[5], 0.5, 1e-6);
  EXPECT_FLOAT_EQ(state[6], 0.01f);
  EXPECT_FLOAT_EQ(state[7], -0.01f);
  EXPECT_EQ(Shape(*m.Find("observation/image")), (std::vector<std::int64_t>{224, 224, 3}));
}

TEST(AdapterReplies, GripperColumnIsConvertedToWisersSign) {
  const std::vector<double> rows = {0, 0, 0, -2, 0, 2, 0.7, 1.0,  // LIBERO: closed
                                    0, 0, 0, -2, 0, 2, 0.7, -1.0};
  transport::NdArray a;
  a.dtype = "<f8";
  a.shape = {2, 8};
  a.data.assign(reinterpret_cast<const char*>(rows.data()), rows.size() * sizeof(double));
  Value reply = Value::Map({});
  reply.Set("actions", transport::EncodeNdArray(a));
  const ActionChunk wiser = DecodeActionReply(reply);
  EXPECT_EQ(wiser.actions[0][7], 1.0);
  const ActionChunk libero = DecodeActionReply(reply, 8, AdapterPreset("libero", "test"));
  EXPECT_EQ(libero.actions[0][7], -1.0);
  EXPECT_EQ(libero.actions[1][7], 1.0);
  EXPECT_EQ(libero.actions[0][3], -2.0);  // the other columns as sent
}

TEST(AdapterMetadata, ParseMetadataResolvesTheAdapterUnderTheFlags) {
  Value metadata = Value::Map({});
  metadata.Set("wiser/adapter", Value::Str("droid"));
  EXPECT_EQ(ParseMetadata(metadata).adapter, AdapterPreset("droid", "test"));
  AdapterChoice flags;
  flags.gripper = GripperConvention::kOpenPositive;
  EXPECT_EQ(ParseMetadata(metadata, flags).adapter.gripper, GripperConvention::kOpenPositive);
  metadata.Set("wiser/gripper", Value::Str("sideways"));
  EXPECT_THAT([&] { ParseMetadata(metadata); },
              ::testing::ThrowsMessage<PolicyError>(::testing::HasSubstr(
                  "wiser/gripper must be one of open_positive, close_positive, closed_fraction, "
                  "got \"sideways\"")));
}

}  // namespace
}  // namespace wiser::policies
