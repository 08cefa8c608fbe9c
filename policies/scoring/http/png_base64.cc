#include "policies/scoring/http/png_base64.h"

#include <cstdint>
#include <stdexcept>
#include <vector>

#include <boost/beast/core/detail/base64.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace wiser::policies {

namespace base64 = boost::beast::detail::base64;

std::string EncodePng(const scenes::ImageRgb8& image) {
  if (image.width <= 0 || image.height <= 0) {
    throw std::invalid_argument("png: cannot encode an empty image (" +
                                std::to_string(image.width) + " x " + std::to_string(image.height) +
                                ")");
  }
  const std::size_t expected = static_cast<std::size_t>(image.width) * image.height * 3;
  if (image.data.size() != expected) {
    throw std::invalid_argument("png: image of " + std::to_string(image.width) + " x " +
                                std::to_string(image.height) + " holds " +
                                std::to_string(image.data.size()) + " bytes; expected " +
                                std::to_string(expected) + " (RGB, 3 bytes per pixel)");
  }
  const cv::Mat rgb(image.height, image.width, CV_8UC3,
                    const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  // Level 1: the fastest zlib setting; the robot-only renders are mostly black
  // and compress well anyway, and PNG is lossless at every level.
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 1};
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", bgr, bytes, params)) {
    throw std::runtime_error("png: OpenCV failed to encode a " + std::to_string(image.width) +
                             " x " + std::to_string(image.height) + " image");
  }
  return std::string(bytes.begin(), bytes.end());
}

std::string Base64Encode(std::string_view bytes) {
  std::string out(base64::encoded_size(bytes.size()), '\0');
  const std::size_t written = base64::encode(out.data(), bytes.data(), bytes.size());
  out.resize(written);
  return out;
}

std::string Base64Decode(std::string_view text) {
  if (text.size() % 4 != 0) {
    throw std::invalid_argument("base64: length " + std::to_string(text.size()) +
                                " is not a multiple of 4");
  }
  std::size_t data_end = text.size();
  while (data_end > 0 && text.size() - data_end < 2 && text[data_end - 1] == '=') --data_end;
  std::string out(base64::decoded_size(text.size()), '\0');
  const auto [written, read] = base64::decode(out.data(), text.data(), data_end);
  if (read != data_end) {
    throw std::invalid_argument("base64: invalid character at position " + std::to_string(read) +
                                " (valid: A-Z a-z 0-9 + / and '=' padding at the end)");
  }
  // One data character left over in the last group encodes no whole byte.
  if (data_end % 4 == 1) {
    throw std::invalid_argument("base64: truncated final group at position " +
                                std::to_string(data_end - 1));
  }
  out.resize(written);
  return out;
}

std::string PngDataUrl(const scenes::ImageRgb8& image) {
  return "data:image/png;base64," + Base64Encode(EncodePng(image));
}

}  // namespace wiser::policies
