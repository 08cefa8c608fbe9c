#include "policies/adapters.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "common/text.h"
#include "scenes/layout.h"

namespace wiser::policies {
namespace {

template <typename E>
E ParseName(const std::string& name, const std::vector<std::string>& names,
            const std::string& what) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    throw std::invalid_argument(what + ": unknown name '" + name +
                                "'; valid: " + common::Join(names));
  }
  return static_cast<E>(it - names.begin());
}

}  // namespace

const std::vector<std::string>& AdapterPresetNames() {
  static const std::vector<std::string> names = {"wiser", "droid", "libero"};
  return names;
}

const std::vector<std::string>& ObservationKeysNames() {
  static const std::vector<std::string> names = {"wiser", "droid", "libero"};
  return names;
}

const std::vector<std::string>& GripperConventionNames() {
  static const std::vector<std::string> names = {"open_positive", "close_positive",
                                                 "closed_fraction"};
  return names;
}

const char* ObservationKeysName(ObservationKeys keys) {
  return ObservationKeysNames()[static_cast<size_t>(keys)].c_str();
}

const char* GripperConventionName(GripperConvention gripper) {
  return GripperConventionNames()[static_cast<size_t>(gripper)].c_str();
}

ObservationKeys ParseObservationKeys(const std::string& name, const std::string& what) {
  return ParseName<ObservationKeys>(name, ObservationKeysNames(), what);
}

GripperConvention ParseGripperConvention(const std::string& name, const std::string& what) {
  return ParseName<GripperConvention>(name, GripperConventionNames(), what);
}

Adapter AdapterPreset(const std::string& name, const std::string& what) {
  // openpi's DROID and LIBERO clients both send 224 x 224 images.
  switch (ParseName<int>(name, AdapterPresetNames(), what)) {
    case 1:
      return {ObservationKeys::kDroid, 224, GripperConvention::kClosedFraction};
    case 2:
      return {ObservationKeys::kLibero, 224, GripperConvention::kClosePositive};
    default:
      return {};
  }
}

nlohmann::json AdapterChoice::ToJson() const {
  nlohmann::json j = nlohmann::json::object();
  if (preset) j["adapter"] = *preset;
  if (image_size) j["image_size"] = *image_size;
  if (gripper) j["gripper"] = GripperConventionName(*gripper);
  return j;
}

Adapter ResolveAdapter(const AdapterChoice& metadata, const AdapterChoice& flags) {
  Adapter a = flags.preset      ? AdapterPreset(*flags.preset, "--adapter")
              : metadata.preset ? AdapterPreset(*metadata.preset, "wiser/adapter")
                                : Adapter{};
  if (flags.image_size) {
    a.image_size = *flags.image_size;
  } else if (metadata.image_size) {
    a.image_size = *metadata.image_size;
  }
  if (flags.gripper) {
    a.gripper = *flags.gripper;
  } else if (metadata.gripper) {
    a.gripper = *metadata.gripper;
  }
  return a;
}

bool Adapter::IsIdentity() const { return *this == Adapter{}; }

nlohmann::json Adapter::ToJson() const {
  return {{"keys", ObservationKeysName(keys)},
          {"image_size", image_size},
          {"gripper", GripperConventionName(gripper)}};
}

Adapter Adapter::FromJson(const nlohmann::json& json) {
  if (!json.is_object()) {
    throw std::invalid_argument(
        "adapter: expected an object with keys, image_size and gripper, "
        "got " +
        json.dump());
  }
  Adapter a;
  const auto text = [&](const char* field) {
    const auto it = json.find(field);
    if (it == json.end() || !it->is_string()) {
      throw std::invalid_argument(std::string("adapter: '") + field + "' must be a name, got " +
                                  (it == json.end() ? "nothing" : it->dump()));
    }
    return it->get<std::string>();
  };
  a.keys = ParseObservationKeys(text("keys"), "adapter.keys");
  a.gripper = ParseGripperConvention(text("gripper"), "adapter.gripper");
  const auto size = json.find("image_size");
  if (size == json.end() || !size->is_number_integer() || size->get<int>() < 0 ||
      size->get<int>() > kMaxAdapterImageSize) {
    throw std::invalid_argument("adapter: 'image_size' must be an integer in [0, " +
                                std::to_string(kMaxAdapterImageSize) + "], got " +
                                (size == json.end() ? "nothing" : size->dump()));
  }
  a.image_size = size->get<int>();
  return a;
}

std::string Adapter::Describe() const {
  if (IsIdentity()) return "wiser";
  std::string text = std::string(ObservationKeysName(keys)) + " keys";
  if (image_size > 0) {
    text += ", " + std::to_string(image_size) + "x" + std::to_string(image_size) + " padded";
  }
  switch (gripper) {
    case GripperConvention::kOpenPositive:
      text += ", gripper +1 open / -1 closed";
      break;
    case GripperConvention::kClosePositive:
      text += ", gripper -1 open / +1 closed";
      break;
    case GripperConvention::kClosedFraction:
      text += ", gripper 0 open / 1 closed";
      break;
  }
  return text;
}

scenes::ImageRgb8 ResizeWithPad(const scenes::ImageRgb8& image, int size) {
  if (size <= 0) throw std::invalid_argument("ResizeWithPad: size must be > 0");
  if (image.width == size && image.height == size) return image;
  if (image.width <= 0 || image.height <= 0) return image;
  // The scale that fits the larger side; the other side rounds down, as
  // openpi's resize_with_pad computes it.
  const double ratio =
      std::max(static_cast<double>(image.width) / size, static_cast<double>(image.height) / size);
  const int w = std::max(1, static_cast<int>(image.width / ratio));
  const int h = std::max(1, static_cast<int>(image.height / ratio));
  const cv::Mat source(image.height, image.width, CV_8UC3,
                       const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat resized;
  cv::resize(source, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  scenes::ImageRgb8 out;
  out.width = size;
  out.height = size;
  out.data.assign(static_cast<size_t>(size) * size * 3, 0);
  const int top = (size - h) / 2, left = (size - w) / 2;
  for (int y = 0; y < h; ++y) {
    std::copy_n(resized.ptr<std::uint8_t>(y), static_cast<size_t>(w) * 3,
                out.data.begin() + (static_cast<size_t>(top + y) * size + left) * 3);
  }
  return out;
}

double GripperToWiser(double value, GripperConvention convention) {
  switch (convention) {
    case GripperConvention::kOpenPositive:
      return value;
    case GripperConvention::kClosePositive:
      return -value;
    case GripperConvention::kClosedFraction:
      return 1.0 - 2.0 * value;
  }
  return value;
}

double DroidGripperPosition(double finger_m) {
  return std::clamp(1.0 - finger_m / scenes::kFingerTargetOpen, 0.0, 1.0);
}

}  // namespace wiser::policies
