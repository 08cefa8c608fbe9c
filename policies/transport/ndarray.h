// numpy arrays and scalars inside msgpack, the openpi way (docs/policies.md,
// "Wire format").
//
// An array travels as a map with BIN keys, in this order:
//   b"__ndarray__": true, b"data": bin (C-order raw bytes), b"dtype": str ("<f4"),
//   b"shape": array of ints.
// A numpy scalar travels as {b"__npgeneric__": true, b"data": value, b"dtype": str}.
// openpi's Python client turns only BIN-keyed maps into arrays, so EncodeNdArray
// always writes BIN keys; the decoders also accept STR keys.
//
// Supported dtypes: |b1 |u1 |i1 <u2 <i2 <u4 <i4 <u8 <i8 <f2 <f4 <f8. Byte order:
// '<' and '=' are the same on the little-endian hosts we run on; 1-byte types may
// carry any of '|', '<', '=', '>'; big-endian multi-byte types ('>f4') are rejected
// rather than silently byte-swapped. Decoded arrays carry the canonical spelling
// ('|' for 1-byte types, '<' otherwise), which is numpy's dtype.str.
//
// Plain data and free functions; no sockets, no shared state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "policies/transport/msgpack_value.h"

namespace wiser::transport {

struct NdArray {
  std::string dtype;                // e.g. "<f4", "|u1"
  std::vector<std::int64_t> shape;  // () for a 0-d array
  std::string data;                 // C-order raw little-endian bytes
  // Element count: the product of shape (1 for a 0-d array).
  std::size_t size() const;
};

// Bytes per element of a supported dtype ("<f4" -> 4). Throws DecodeError naming
// the dtype and listing the supported ones.
std::size_t DtypeItemSize(std::string_view dtype);

// The openpi map for `array`, dtype written in canonical form. Throws
// std::invalid_argument if the dtype is unsupported, a dimension is negative, or
// data.size() != size() * itemsize.
Value EncodeNdArray(const NdArray& array);

// A map with an "__ndarray__" key (bin or str).
bool IsNdArray(const Value& value);

// Validates and copies out the array. Throws DecodeError naming the problem:
//   "ndarray: missing key 'shape'", "ndarray: 'data' must be bin, got str",
//   "ndarray: unknown dtype 'c16'; supported: |b1 |u1 ...",
//   "ndarray: big-endian dtype '>f4' is not supported; send little-endian '<f4'",
//   "ndarray: negative dimension -1 in shape [2, -1]",
//   "ndarray: data has 12 bytes, shape [2, 3] of <f4 needs 24".
NdArray DecodeNdArray(const Value& value);

// Every element as double, in C order. Any integer or float dtype (<f2 included);
// throws DecodeError for |b1. int64/uint64 values beyond 2^53 round.
std::vector<double> NdArrayToDoubles(const NdArray& array);

// A map with an "__npgeneric__" key (bin or str).
bool IsNpGeneric(const Value& value);

// The scalar as a plain Value: Bool for |b1, Int for integer dtypes (an integral
// float is accepted), Float for float dtypes (an int is accepted). Throws
// DecodeError for a missing key, an unknown dtype or a value of the wrong kind.
Value DecodeNpGeneric(const Value& value);

// "[2, 3]"; for messages.
std::string ShapeString(const std::vector<std::int64_t>& shape);

}  // namespace wiser::transport
