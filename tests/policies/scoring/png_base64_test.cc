#include "policies/scoring/http/png_base64.h"

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace wiser::policies {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

scenes::ImageRgb8 Gradient(int width, int height) {
  scenes::ImageRgb8 image;
  image.width = width;
  image.height = height;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.data.push_back(static_cast<std::uint8_t>(x));
      image.data.push_back(static_cast<std::uint8_t>(y));
      image.data.push_back(static_cast<std::uint8_t>(x * 7 + y * 3));
    }
  }
  return image;
}

std::uint32_t BigEndian(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | static_cast<std::uint8_t>(bytes[at + i]);
  return v;
}

TEST(Base64Test, Rfc4648TestVectors) {
  const std::vector<std::pair<std::string, std::string>> vectors = {{"", ""},
                                                                    {"f", "Zg=="},
                                                                    {"fo", "Zm8="},
                                                                    {"foo", "Zm9v"},
                                                                    {"foob", "Zm9vYg=="},
                                                                    {"fooba", "Zm9vYmE="},
                                                                    {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, encoded] : vectors) {
    EXPECT_EQ(Base64Encode(plain), encoded) << plain;
    EXPECT_EQ(Base64Decode(encoded), plain) << encoded;
  }
}

TEST(Base64Test, EveryByteValueRoundTrips) {
  std::string bytes;
  for (int i = 0; i < 256; ++i) bytes.push_back(static_cast<char>(i));
  for (std::size_t n = 0; n <= bytes.size(); n += 37) {
    const std::string part = bytes.substr(0, n) + bytes.substr(256 - n % 3);
    EXPECT_EQ(Base64Decode(Base64Encode(part)), part) << n;
  }
  EXPECT_EQ(Base64Encode("\xff\xfe\xfd"), "//79");
}

TEST(Base64Test, DecodeRejectsMalformedInput) {
  EXPECT_THAT(ErrorOf([] { Base64Decode("Zg="); }), HasSubstr("length 3 is not a multiple of 4"));
  EXPECT_THAT(ErrorOf([] { Base64Decode("Zm9v!A=="); }),
              HasSubstr("invalid character at position 4"));
  EXPECT_THAT(ErrorOf([] { Base64Decode("Zg==Zg=="); }),
              HasSubstr("invalid character at position 2"));
  EXPECT_THAT(ErrorOf([] { Base64Decode("Z==="); }), HasSubstr("invalid character at position 1"));
  EXPECT_THAT(ErrorOf([] { Base64Decode("Zm9vY==="); }),
              HasSubstr("invalid character at position 5"));
}

TEST(PngTest, EncodesLosslesslyAndDeterministically) {
  const scenes::ImageRgb8 image = Gradient(448, 224);
  const std::string png = EncodePng(image);
  EXPECT_EQ(png, EncodePng(image));
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(BigEndian(png, 16), 448u);
  EXPECT_EQ(BigEndian(png, 20), 224u);
  EXPECT_EQ(png[24], 8);  // bit depth
  EXPECT_EQ(png[25], 2);  // colour type: RGB

  const std::vector<std::uint8_t> bytes(png.begin(), png.end());
  const cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  ASSERT_EQ(bgr.cols, 448);
  ASSERT_EQ(bgr.rows, 224);
  for (int y = 0; y < 224; ++y) {
    for (int x = 0; x < 448; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const std::size_t i = (static_cast<std::size_t>(y) * 448 + x) * 3;
      ASSERT_EQ(p[2], image.data[i]) << x << "," << y;
      ASSERT_EQ(p[1], image.data[i + 1]) << x << "," << y;
      ASSERT_EQ(p[0], image.data[i + 2]) << x << "," << y;
    }
  }
}

TEST(PngTest, DataUrlIsBase64OfThePng) {
  const scenes::ImageRgb8 image = Gradient(5, 3);
  const std::string url = PngDataUrl(image);
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(url.substr(0, prefix.size()), prefix);
  EXPECT_EQ(Base64Decode(url.substr(prefix.size())), EncodePng(image));
}

TEST(PngTest, RejectsEmptyAndInconsistentImages) {
  EXPECT_THAT(ErrorOf([] { EncodePng(scenes::ImageRgb8{}); }),
              HasSubstr("cannot encode an empty image (0 x 0)"));
  scenes::ImageRgb8 short_data = Gradient(4, 4);
  short_data.data.pop_back();
  EXPECT_THAT(ErrorOf([&] { EncodePng(short_data); }),
              HasSubstr("image of 4 x 4 holds 47 bytes; expected 48"));
}

}  // namespace
}  // namespace wiser::policies
