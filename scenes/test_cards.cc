#include "scenes/test_cards.h"

#include <filesystem>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "scenes/image.h"

namespace wiser::scenes {
namespace {

ImageRgb8 FromMat(const cv::Mat& rgb) {
  ImageRgb8 image{rgb.cols, rgb.rows, {}};
  image.data.assign(rgb.data, rgb.data + rgb.total() * 3);
  return image;
}

}  // namespace

std::vector<std::string> WriteTestCards(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("test cards: cannot create '" + dir + "': " + ec.message());
  const int n = 256;
  std::vector<std::string> paths;
  for (int card = 0; card < 3; ++card) {
    cv::Mat rgb(n, n, CV_8UC3, cv::Scalar(255, 255, 255));
    const int thickness = 18;
    if (card == 0) {
      cv::circle(rgb, {n / 2, n / 2}, 90, cv::Scalar(220, 30, 30), thickness, cv::LINE_AA);
    } else if (card == 1) {
      const std::vector<cv::Point> triangle{{n / 2, 30}, {n - 30, n - 45}, {30, n - 45}};
      cv::polylines(rgb, triangle, true, cv::Scalar(20, 140, 40), thickness, cv::LINE_AA);
    } else {
      cv::rectangle(rgb, {45, 45}, {n - 45, n - 45}, cv::Scalar(30, 60, 200), thickness,
                    cv::LINE_AA);
    }
    // A digit in the corner shows orientation (upright, not mirrored).
    cv::putText(rgb, std::to_string(card + 1), {n / 2 - 22, n / 2 + 24}, cv::FONT_HERSHEY_SIMPLEX,
                2.2, cv::Scalar(0, 0, 0), 7, cv::LINE_AA);
    const char* names[] = {"card-circle.png", "card-triangle.png", "card-square.png"};
    const std::string path = (std::filesystem::path(dir) / names[card]).string();
    WritePng(path, FromMat(rgb));
    paths.push_back(path);
  }
  return paths;
}

}  // namespace wiser::scenes
