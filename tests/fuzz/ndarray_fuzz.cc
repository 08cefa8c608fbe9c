// libFuzzer target: the numpy-array decoder of the openpi convention
// (transport::DecodeNdArray / DecodeNpGeneric / NdArrayToDoubles) on every map
// of a decoded msgpack document. A decoded array re-encodes to a map that
// decodes to the same array.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "policies/transport/msgpack_value.h"
#include "policies/transport/ndarray.h"

namespace {

using wiser::transport::DecodeError;
using wiser::transport::NdArray;
using wiser::transport::Value;

void Visit(const Value& value) {
  if (wiser::transport::IsNdArray(value)) {
    try {
      const NdArray array = wiser::transport::DecodeNdArray(value);
      const NdArray again = wiser::transport::DecodeNdArray(wiser::transport::EncodeNdArray(array));
      if (again.dtype != array.dtype || again.shape != array.shape || again.data != array.data) {
        std::abort();
      }
      if (array.dtype != "|b1") {
        if (wiser::transport::NdArrayToDoubles(array).size() != array.size()) std::abort();
      }
      (void)wiser::transport::ShapeString(array.shape);
    } catch (const DecodeError&) {
    }
  }
  if (wiser::transport::IsNpGeneric(value)) {
    try {
      (void)wiser::transport::DecodeNpGeneric(value);
    } catch (const DecodeError&) {
    }
  }
  if (value.is_array()) {
    for (const Value& item : value.as_array()) Visit(item);
  } else if (value.is_map()) {
    for (const auto& [key, item] : value.as_map()) Visit(item);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Value value;
  try {
    value = wiser::transport::Unpack(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const DecodeError&) {
    return 0;
  }
  Visit(value);
  return 0;
}
