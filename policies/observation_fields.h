// The observation map of one policy query as a table of named fields: the
// socket protocol's keys, dtypes and shapes (docs/policies.md), in the order
// the socket sends them. The one place those names exist: the openpi codec
// (openpi_messages.cc) packs these fields into msgpack, the Python module
// (python/) hands them to Python as numpy arrays.
//
// Array fields borrow the Observation's buffers (images, depth, point cloud)
// or own converted bytes (the float32 state and TCP pose, images an adapter
// resized): the
// Observation must outlive the fields. Plain data, no shared state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "policies/policy.h"

namespace wiser::policies {

struct ObservationField {
  enum class Kind { kArray, kString, kInt };
  std::string key;  // e.g. "observation/image"
  Kind kind = Kind::kArray;
  // kArray: numpy's dtype.str ("|u1", "<f4", "<u2"), the shape, and the
  // elements' bytes in C order (Data(), `bytes` long).
  std::string dtype;
  std::vector<std::int64_t> shape;
  const void* borrowed = nullptr;  // into the Observation, or null: the bytes are `owned`
  std::size_t bytes = 0;
  std::string owned;         // kArray: converted bytes when not borrowed; kString: the text
  std::int64_t integer = 0;  // kInt

  const char* Data() const { return borrowed ? static_cast<const char*>(borrowed) : owned.data(); }
};

// The fields of `observation` that `info` asks for, in the keys, image size
// and state layout of info.adapter (adapters.h), in wire order:
// observation/image, observation/wrist_image (if requested), observation/state,
// the optional observations (first_image, depth, segmentation, point_cloud and
// point_cloud_rgb, tcp_pose), then prompt, wiser/task_id, wiser/episode and
// wiser/step. The `endpoint` key of episode events is the codec's, not a field.
// Precondition: observation.episode and its task are set.
std::vector<ObservationField> ObservationFields(const Observation& observation,
                                                const PolicyInfo& info);

// A shape as numpy prints it, for messages: "(20, 7)", "(9,)".
std::string ShapeText(const std::vector<std::int64_t>& shape);

}  // namespace wiser::policies
