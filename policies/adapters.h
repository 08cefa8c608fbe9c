// Input/output adapters: the observation and action conventions of the policy
// families users bring, so that a checkpoint served with its own, unmodified
// config reads what it was trained on (docs/policies.md#adapters).
//
//   keys        which observation keys and state layout are sent: wiser's
//               (observation/image, observation/wrist_image, 9 joints), DROID's
//               (openpi pi0_droid: observation/exterior_image_1_left,
//               observation/wrist_image_left, observation/joint_position,
//               observation/gripper_position) or LIBERO's (openpi pi0_libero:
//               observation/image, observation/wrist_image, an 8-number
//               end-effector state)
//   image_size  0 sends the images as rendered; N resizes every RGB image
//               with padding to N x N (aspect kept, centred on black), as
//               openpi's clients do before they send
//   gripper     the sign of the last action column: wiser's (+1 open, -1
//               closed), robosuite/LIBERO's (-1 open, +1 closed) or DROID's
//               closed fraction (0 open, 1 closed); converted to wiser's
//               before the action is recorded and executed
//
// The presets "wiser", "droid" and "libero" set all three; the policy's
// metadata (`wiser/adapter`, `wiser/image_size`, `wiser/gripper`) or the
// flags of `wiser eval` / `wiser serve` (which win) choose them. Pure
// functions over values; safe from any thread.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scenes/image.h"

namespace wiser::policies {

enum class ObservationKeys { kWiser, kDroid, kLibero };
enum class GripperConvention { kOpenPositive, kClosePositive, kClosedFraction };

inline constexpr int kMaxAdapterImageSize = 1024;

struct Adapter {
  ObservationKeys keys = ObservationKeys::kWiser;
  int image_size = 0;  // 0: as rendered; else the square side (px)
  GripperConvention gripper = GripperConvention::kOpenPositive;

  // True for wiser's own conventions (nothing is changed).
  bool IsIdentity() const;
  // {"keys": "droid", "image_size": 224, "gripper": "closed_fraction"}.
  nlohmann::json ToJson() const;
  // Parses ToJson's form; throws std::invalid_argument naming the field, the
  // value and what is valid.
  static Adapter FromJson(const nlohmann::json& json);
  // "droid keys, 224x224 padded, gripper 0 open / 1 closed"; "wiser" for the
  // identity.
  std::string Describe() const;
  bool operator==(const Adapter& o) const {
    return keys == o.keys && image_size == o.image_size && gripper == o.gripper;
  }
};

// What the policy's metadata or the flags chose; an unset field falls
// through to the next source.
struct AdapterChoice {
  std::optional<std::string> preset;  // a name of AdapterPresetNames()
  std::optional<int> image_size;
  std::optional<GripperConvention> gripper;
  bool empty() const { return !preset && !image_size && !gripper; }
  // Only the set fields: {"adapter": "droid", "image_size": 256}.
  nlohmann::json ToJson() const;
};

// The adapter in force: each field from the flags, else the metadata, else
// the preset (the flags', else the metadata's, else "wiser"). Throws
// std::invalid_argument for an unknown preset name.
Adapter ResolveAdapter(const AdapterChoice& metadata, const AdapterChoice& flags);

// The presets' names: "wiser", "droid", "libero".
const std::vector<std::string>& AdapterPresetNames();
// The names of each field's values, as metadata and flags write them.
const std::vector<std::string>& ObservationKeysNames();    // wiser, droid, libero
const std::vector<std::string>& GripperConventionNames();  // open_positive, close_positive,
                                                           // closed_fraction
// Throw std::invalid_argument naming `what` (the key or flag), the value and
// the valid names.
Adapter AdapterPreset(const std::string& name, const std::string& what);
ObservationKeys ParseObservationKeys(const std::string& name, const std::string& what);
GripperConvention ParseGripperConvention(const std::string& name, const std::string& what);
const char* ObservationKeysName(ObservationKeys keys);
const char* GripperConventionName(GripperConvention gripper);

// `image` scaled to fit `size` x `size` with its aspect ratio kept
// (bilinear), centred on black: openpi's image_tools.resize_with_pad. A
// square image of that size is returned unchanged.
scenes::ImageRgb8 ResizeWithPad(const scenes::ImageRgb8& image, int size);

// A gripper value in `convention` as wiser's (+1 open, -1 closed). Values
// outside the convention's range map outside [-1, 1], where the runner
// clamps and counts them like any out-of-range entry.
double GripperToWiser(double value, GripperConvention convention);
// Wiser's finger opening (finger joint position, m, 0 closed .. 0.04 open)
// as DROID's gripper_position (0 open .. 1 closed), clamped to [0, 1].
double DroidGripperPosition(double finger_m);

}  // namespace wiser::policies
