// The Parquet writer's and the exporter factory's documented errors. The
// files' contents are checked by independent readers in export_test.py.
#include "datasets/parquet_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <vector>

#include "datasets/exporter.h"
#include "datasets/video_writer.h"

namespace wiser::datasets {
namespace {

using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("wiser_parquet_test_" + name)).string();
}

TEST(ParquetColumn, RefusesAValueOfAnotherTypeNamingBoth) {
  ParquetColumn column({"action", ParquetType::kFloat, true});
  try {
    column.AddInt64(3);
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("column 'action' is a list of float, given int64"));
  }
  const float v[2] = {1, 2};
  column.AddFloatList(v, 2);
  EXPECT_EQ(column.rows(), 1u);
  EXPECT_EQ(column.values(), 2u);
}

TEST(ParquetFileWriter, RefusesRowGroupsOfUnequalLengthAndLeavesNoFile) {
  const std::string path = TempPath("unequal.parquet");
  std::filesystem::remove(path);
  {
    ParquetFileWriter writer(path, {{"a", ParquetType::kInt64, false},
                                    {"b", ParquetType::kDouble, false}});
    auto columns = writer.NewColumns();
    columns[0].AddInt64(1);
    columns[0].AddInt64(2);
    columns[1].AddDouble(0.5);
    try {
      writer.WriteRowGroup(columns);
      FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("column 'b' has 1 rows, column 'a' 2"));
    }
  }
  EXPECT_FALSE(std::filesystem::exists(path));  // never closed: nothing under the name
}

TEST(ParquetFileWriter, WritesTheMagicAroundTheFooter) {
  const std::string path = TempPath("magic.parquet");
  ParquetFileWriter writer(path, {{"x", ParquetType::kString, true}});
  auto columns = writer.NewColumns();
  columns[0].AddStringList({"a", "bc"});
  columns[0].AddStringList({});
  writer.WriteRowGroup(columns);
  writer.Close({{"k", "v"}});
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 12u);
  EXPECT_EQ(bytes.substr(0, 4), "PAR1");
  EXPECT_EQ(bytes.substr(bytes.size() - 4), "PAR1");
  std::filesystem::remove(path);
}

TEST(ParquetColumn, NestedRowsMustHaveTheColumnsDepthAndNoEmptyDimension) {
  ParquetColumn column({"stats/observation.images.main/mean", ParquetType::kDouble, true, 3});
  const double v[3] = {0.25, 0.5, 0.75};
  column.AddDoubleTensor(v, {3, 1, 1});
  EXPECT_EQ(column.rows(), 1u);
  EXPECT_EQ(column.values(), 3u);
  try {
    column.AddDoubleTensor(v, {3});
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a depth-3 list of double, given a list of double"));
  }
  try {
    column.AddDoubleList(v, 3);
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a depth-3 list of double"));
  }
  EXPECT_THROW(column.AddDoubleTensor(v, {3, 0, 1}), std::invalid_argument);
}

TEST(ConcatenateVideos, RefusesVideosEncodedDifferentlyAndLeavesNoFile) {
  const std::string a = TempPath("a.mp4"), b = TempPath("b.mp4"), out = TempPath("ab.mp4");
  std::filesystem::remove(out);
  for (const auto& [path, width] : {std::pair{a, 16}, std::pair{b, 32}}) {
    VideoWriter video(path, width, 16, 20, VideoCodec::kH264);
    const std::vector<std::uint8_t> frame(static_cast<std::size_t>(width) * 16 * 3, 128);
    for (int f = 0; f < 3; ++f) video.AddFrame(frame.data());
    video.Close();
  }
  EXPECT_EQ(ConcatenateVideos({a, a}, out, 20), (std::vector<std::int64_t>{3, 3}));
  std::filesystem::remove(out);
  try {
    ConcatenateVideos({a, b}, out, 20);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("its stream differs from " + a));
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  try {
    ConcatenateVideos({TempPath("missing.mp4")}, out, 20);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.mp4: cannot open"));
  }
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(ExportFactories, NameTheValidChoices) {
  try {
    MakeExporter("lerobot-v9", ExportOptions{});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown format 'lerobot-v9'; valid: lerobot-v2.1, lerobot-v3, rlds"));
  }
  try {
    ParseVideoCodec("vp9");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown codec 'vp9'; valid: h264, av1"));
  }
  EXPECT_THROW(VideoWriter(TempPath("odd.mp4"), 15, 16, 20, VideoCodec::kH264), std::invalid_argument);
}

}  // namespace
}  // namespace wiser::datasets
