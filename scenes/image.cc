#include "scenes/image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/file_io.h"

namespace wiser::scenes {

ImageRgb8 ReadImageRgb(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("image: file '" + path + "' does not exist or is not a file");
  }
  cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty()) {
    throw std::runtime_error("image: '" + path +
                             "' is not a readable image (valid: PNG or JPEG, 8-bit)");
  }
  if (raw.depth() != CV_8U) {
    cv::Mat converted;
    raw.convertTo(converted, CV_8U, raw.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
    raw = converted;
  }
  cv::Mat rgb;
  if (raw.channels() == 4) {
    // Composite onto white: pictures in WISER sit on a white card.
    rgb.create(raw.rows, raw.cols, CV_8UC3);
    for (int r = 0; r < raw.rows; ++r) {
      const auto* src = raw.ptr<cv::Vec4b>(r);
      auto* dst = rgb.ptr<cv::Vec3b>(r);
      for (int c = 0; c < raw.cols; ++c) {
        const int a = src[c][3];
        for (int k = 0; k < 3; ++k) {
          dst[c][2 - k] = static_cast<std::uint8_t>((src[c][k] * a + 255 * (255 - a) + 127) / 255);
        }
      }
    }
  } else if (raw.channels() == 3) {
    cv::cvtColor(raw, rgb, cv::COLOR_BGR2RGB);
  } else if (raw.channels() == 1) {
    cv::cvtColor(raw, rgb, cv::COLOR_GRAY2RGB);
  } else {
    throw std::runtime_error("image: '" + path + "' has " + std::to_string(raw.channels()) +
                             " channels; valid: 1, 3 or 4");
  }
  ImageRgb8 out;
  out.width = rgb.cols;
  out.height = rgb.rows;
  out.data.resize(static_cast<size_t>(out.width) * out.height * 3);
  for (int r = 0; r < rgb.rows; ++r) {
    std::copy_n(rgb.ptr<std::uint8_t>(r), out.width * 3, out.data.data() + r * out.width * 3);
  }
  return out;
}

void WritePng(const std::string& path, const ImageRgb8& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::runtime_error("image: cannot write '" + path + "': image is empty or malformed");
  }
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", bgr, bytes)) {
    throw std::runtime_error("image: PNG encoding failed for '" + path + "'");
  }
  common::WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

ImageRgb8 DepthToRgb(const ImageDepth& depth, float min_m, float max_m) {
  ImageRgb8 out{depth.width, depth.height, {}};
  out.data.resize(depth.data.size() * 3);
  const float span = std::max(max_m - min_m, 1e-6f);
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const float d = depth.data[i];
    std::uint8_t v = 0;
    if (d > 0) {
      const float t = std::clamp((d - min_m) / span, 0.0f, 1.0f);
      v = static_cast<std::uint8_t>(255.0f - 235.0f * t);
    }
    out.data[3 * i] = out.data[3 * i + 1] = out.data[3 * i + 2] = v;
  }
  return out;
}

ImageRgb8 LabelsToRgb(const ImageLabel& labels) {
  ImageRgb8 out{labels.width, labels.height, {}};
  out.data.resize(labels.data.size() * 3);
  for (size_t i = 0; i < labels.data.size(); ++i) {
    const std::uint32_t id = labels.data[i];
    if (id == 0) continue;
    // Golden-ratio hue walk gives well-separated colours for small ids.
    const double h = std::fmod(id * 0.618033988749895, 1.0) * 6.0;
    const int sector = static_cast<int>(h);
    const double f = h - sector;
    const double v = 1.0, s = 0.75 + 0.25 * ((id / 7) % 2);
    const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double r = 0, g = 0, b = 0;
    switch (sector % 6) {
      case 0:
        r = v;
        g = t;
        b = p;
        break;
      case 1:
        r = q;
        g = v;
        b = p;
        break;
      case 2:
        r = p;
        g = v;
        b = t;
        break;
      case 3:
        r = p;
        g = q;
        b = v;
        break;
      case 4:
        r = t;
        g = p;
        b = v;
        break;
      default:
        r = v;
        g = p;
        b = q;
        break;
    }
    out.data[3 * i] = static_cast<std::uint8_t>(255 * r);
    out.data[3 * i + 1] = static_cast<std::uint8_t>(255 * g);
    out.data[3 * i + 2] = static_cast<std::uint8_t>(255 * b);
  }
  return out;
}

}  // namespace wiser::scenes
