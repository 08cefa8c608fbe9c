// A msgpack value as JSON, for logs and run records: what a peer sent (its
// handshake metadata, a reply's timing maps), readable without msgpack.
//
// Plain functions over plain data; no sockets, no shared state.
#pragma once

#include <nlohmann/json.hpp>

#include "policies/transport/msgpack_value.h"

namespace wiser::transport {

// A JSON summary of `value`: nil, bools, numbers, strings, arrays and maps as
// themselves; numpy arrays (ndarray.h) become {"ndarray": dtype, "shape":
// [...]} ({"ndarray": "invalid", "error": ...} when malformed); bins become
// {"bin_bytes": size}. Map keys that are neither str nor bin are written as
// their JSON text. Never throws for a well-formed Value.
nlohmann::json ValueToJson(const Value& value);

// The msgpack value of plain JSON data (what a Python policy's metadata map
// arrives as): null, bools, integers (signed, or unsigned above INT64_MAX),
// floats (float64), strings, arrays and objects (str keys, in nlohmann::json's
// sorted order). Never throws.
Value JsonToValue(const nlohmann::json& json);

}  // namespace wiser::transport
