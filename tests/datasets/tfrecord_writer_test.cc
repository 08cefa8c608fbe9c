// CRC-32C against its published check value, and the TFRecord framing.
// Whole files are read back by python3-crc32c and python3-protobuf in
// export_test.py.
#include "datasets/tfrecord_writer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace wiser::datasets {
namespace {

TEST(Crc32c, GivesTheCheckValue) {
  EXPECT_EQ(Crc32c("123456789", 9), 0xe3069283u);  // CRC-32C's check value (RFC 3720 B.4)
  EXPECT_EQ(Crc32c("", 0), 0u);
  // Lengths that are not a multiple of 8 take the byte tail of the fast path.
  const std::string text = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32c(text.data(), text.size()), 0x22620404u);  // as python3-crc32c gives
}

TEST(TfRecordWriter, FramesARecord) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "wiser_tfrecord_test.tfrecord").string();
  {
    TfRecordWriter writer(path);
    writer.Write("abc");
    writer.Close();
    EXPECT_EQ(writer.bytes(), 8u + 4u + 3u + 4u);
  }
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), 19u);
  std::uint64_t length = 0;
  std::uint32_t length_crc = 0, data_crc = 0;
  std::memcpy(&length, bytes.data(), 8);
  std::memcpy(&length_crc, bytes.data() + 8, 4);
  std::memcpy(&data_crc, bytes.data() + 15, 4);
  EXPECT_EQ(length, 3u);
  EXPECT_EQ(length_crc, MaskedCrc32c(bytes.data(), 8));
  EXPECT_EQ(bytes.substr(12, 3), "abc");
  EXPECT_EQ(data_crc, MaskedCrc32c("abc", 3));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace wiser::datasets
