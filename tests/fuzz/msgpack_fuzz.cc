// libFuzzer target: the msgpack decoder (transport::Unpack), the only entry
// point for bytes from a policy. Whatever it accepts must survive a round trip:
// Pack(Unpack(b)) decodes and packs to the same bytes again (the shortest
// encodings, float widths and key types kept). Bytes, not Value equality:
// a NaN never equals itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "policies/transport/msgpack_value.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using wiser::transport::Value;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  Value value;
  try {
    value = wiser::transport::Unpack(bytes);
  } catch (const wiser::transport::DecodeError&) {
    return 0;  // rejected with a message: fine
  }
  const std::string repacked = wiser::transport::Pack(value);
  if (wiser::transport::Pack(wiser::transport::Unpack(repacked)) != repacked) std::abort();
  (void)value.DebugString();
  return 0;
}
