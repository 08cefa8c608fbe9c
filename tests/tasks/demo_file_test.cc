#include "tasks/demo_file.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace wiser::tasks {
namespace {

using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("wiser-demo-test-" + name)).string();
}

TEST(DemoFile, UncommittedWriterLeavesNoFile) {
  const std::string path = TempPath("uncommitted.h5");
  {
    DemoFileWriter writer(path, DemoFileInfo{"animal", Split::kTest, "v", "[]"});
    EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(DemoFile, ReadingANonHdf5FileNamesIt) {
  const std::string path = TempPath("not.h5");
  std::ofstream(path) << "not hdf5";
  EXPECT_THAT(
      [&] { ListDemoTrajectories(path); },
      ::testing::ThrowsMessage<std::runtime_error>(HasSubstr(path + ": not a readable HDF5 file")));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace wiser::tasks
