#include "scenes/urdf_model.h"

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenes/world.h"

namespace wiser::scenes {
namespace {

using ::testing::HasSubstr;

std::string Robot(const std::string& body) {
  return "<?xml version=\"1.0\"?><robot name=\"r\">" + body + "</robot>";
}

std::string Link(const std::string& name, double mass = 1.0) {
  return "<link name=\"" + name + "\"><inertial><mass value=\"" + std::to_string(mass) +
         "\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/>"
         "</inertial></link>";
}

TEST(UrdfModel, BundledPandaHasTheExpectedStructure) {
  const UrdfModel model = LoadUrdf(BundledPandaUrdf());
  EXPECT_EQ(model.root, "panda_link0");
  int revolute = 0, prismatic = 0;
  for (const auto& joint : model.joints) {
    revolute += joint.type == JointType::kRevolute;
    prismatic += joint.type == JointType::kPrismatic;
  }
  EXPECT_EQ(revolute, 7);
  EXPECT_EQ(prismatic, 2);
  const UrdfJoint& mimic = model.Joint("panda_finger_joint2");
  ASSERT_TRUE(mimic.mimic.has_value());
  EXPECT_EQ(mimic.mimic->joint, "panda_finger_joint1");
  EXPECT_DOUBLE_EQ(model.Joint("panda_joint4").lower, -3.0718);
  EXPECT_DOUBLE_EQ(model.Joint("panda_joint4").upper, -0.0698);
  EXPECT_NO_THROW(model.Link("panda_hand_tcp"));
  EXPECT_NO_THROW(model.Link("panda_wrist_camera"));
  for (const auto& link : model.links) {
    if (link.inertial) EXPECT_GT(link.inertial->mass, 0) << link.name;
  }
}

TEST(UrdfModel, MissingFileNamesThePath) {
  EXPECT_THAT([] { LoadUrdf("/nonexistent/arm.urdf"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("/nonexistent/arm.urdf: cannot open the file")));
}

TEST(UrdfModel, UnparsableXmlIsAnErrorNamingTheSource) {
  EXPECT_THAT(
      [] { ParseUrdf("<robot name=\"r\"><link name=", "broken.urdf"); },
      ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("broken.urdf: not a valid URDF")));
}

TEST(UrdfModel, NonPositiveMassIsRejectedWithTheValue) {
  const std::string xml = Robot(Link("base") + Link("arm", -2.5) +
                                "<joint name=\"j\" type=\"fixed\"><parent link=\"base\"/>"
                                "<child link=\"arm\"/></joint>");
  EXPECT_THAT([&] { ParseUrdf(xml, "neg.urdf"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("link 'arm' has mass -2.5; valid: a finite mass > 0 kg")));
  const std::string zero = Robot(Link("base", 0.0));
  EXPECT_THAT([&] { ParseUrdf(zero, "zero.urdf"); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("link 'base' has mass 0")));
}

TEST(UrdfModel, MimicOfAMissingJointIsRejected) {
  const std::string xml = Robot(
      Link("base") + Link("a") + Link("b") +
      "<joint name=\"j1\" type=\"prismatic\"><parent link=\"base\"/><child link=\"a\"/>"
      "<axis xyz=\"0 1 0\"/><limit lower=\"0\" upper=\"0.04\" effort=\"20\" velocity=\"0.2\"/>"
      "</joint>"
      "<joint name=\"j2\" type=\"prismatic\"><parent link=\"base\"/><child link=\"b\"/>"
      "<axis xyz=\"0 -1 0\"/><limit lower=\"0\" upper=\"0.04\" effort=\"20\" velocity=\"0.2\"/>"
      "<mimic joint=\"j9\"/></joint>");
  EXPECT_THAT([&] { ParseUrdf(xml, "mimic.urdf"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("joint 'j2' mimics missing joint 'j9'; valid: j1")));
}

TEST(UrdfModel, UnknownLinkAndJointLookupsListValidNames) {
  const UrdfModel model = LoadUrdf(BundledPandaUrdf());
  EXPECT_THAT([&] { model.Joint("panda_joint9"); },
              ::testing::ThrowsMessage<std::out_of_range>(
                  HasSubstr("no joint 'panda_joint9'; valid: panda_joint1")));
  EXPECT_THAT([&] { model.Link("gripper"); },
              ::testing::ThrowsMessage<std::out_of_range>(HasSubstr("no link 'gripper'; valid: ")));
}

TEST(UrdfModel, MeshGeometryIsUnsupported) {
  const std::string xml = Robot(
      "<link name=\"base\"><visual><geometry><mesh filename=\"base.stl\"/></geometry></visual>"
      "</link>");
  EXPECT_THAT([&] { ParseUrdf(xml, "mesh.urdf"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("visual 0 of link 'base' uses a mesh; valid geometry: box, cylinder, "
                            "sphere")));
}

TEST(UrdfModel, RevoluteJointWithoutLimitsIsRejected) {
  const std::string xml = Robot(Link("base") + Link("a") +
                                "<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/>"
                                "<child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>");
  // urdfdom itself refuses a revolute joint without <limit>.
  EXPECT_THROW(ParseUrdf(xml, "nolimit.urdf"), std::runtime_error);
}

}  // namespace
}  // namespace wiser::scenes
