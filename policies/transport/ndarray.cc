#include "policies/transport/ndarray.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace wiser::transport {
namespace {

constexpr const char* kSupportedDtypes =
    "|b1 |u1 |i1 <u2 <i2 <u4 <i4 <u8 <i8 <f2 <f4 <f8 ('=' is accepted for '<')";

struct Dtype {
  char kind = 0;  // 'b', 'u', 'i', 'f'
  std::size_t itemsize = 0;
  std::string canonical;  // numpy's dtype.str
};

// Parses a numpy dtype string; on failure returns false and sets `error` (no
// "ndarray: " prefix), so that encoder and decoder can throw their own types.
bool ParseDtype(std::string_view text, Dtype& dtype, std::string& error) {
  auto unknown = [&] {
    error = "unknown dtype '" + std::string(text) + "'; supported: " + kSupportedDtypes;
    return false;
  };
  if (text.size() != 3) return unknown();
  const char order = text[0];
  const char kind = text[1];
  const char digits = text[2];
  if (order != '<' && order != '=' && order != '|' && order != '>') return unknown();
  std::size_t itemsize = 0;
  switch (kind) {
    case 'b':
      itemsize = digits == '1' ? 1 : 0;
      break;
    case 'u':
    case 'i':
      itemsize = (digits == '1' || digits == '2' || digits == '4' || digits == '8')
                     ? static_cast<std::size_t>(digits - '0')
                     : 0;
      break;
    case 'f':
      itemsize = (digits == '2' || digits == '4' || digits == '8')
                     ? static_cast<std::size_t>(digits - '0')
                     : 0;
      break;
    default:
      break;
  }
  if (itemsize == 0) return unknown();
  if (itemsize > 1 && order == '>') {
    error = "big-endian dtype '" + std::string(text) + "' is not supported; send little-endian '<" +
            std::string(text.substr(1)) + "'";
    return false;
  }
  if (itemsize > 1 && order == '|') {
    error = "dtype '" + std::string(text) +
            "': '|' (no byte order) is only valid for 1-byte types; use '<" +
            std::string(text.substr(1)) + "'";
    return false;
  }
  dtype.kind = kind;
  dtype.itemsize = itemsize;
  dtype.canonical = std::string(1, itemsize == 1 ? '|' : '<') + kind + digits;
  return true;
}

// Checks shape and data size against the dtype; returns an error text or "".
std::string CheckLayout(const Dtype& dtype, const std::vector<std::int64_t>& shape,
                        std::size_t data_bytes) {
  std::size_t count = 1;
  for (const std::int64_t dim : shape) {
    if (dim < 0) {
      return "negative dimension " + std::to_string(dim) + " in shape " + ShapeString(shape);
    }
    const auto d = static_cast<std::uint64_t>(dim);
    if (d != 0 && count > std::numeric_limits<std::size_t>::max() / dtype.itemsize / d) {
      return "shape " + ShapeString(shape) + " of " + dtype.canonical + " is too large";
    }
    count *= static_cast<std::size_t>(d);
  }
  const std::size_t needed = count * dtype.itemsize;
  if (data_bytes != needed) {
    return "data has " + std::to_string(data_bytes) + " bytes, shape " + ShapeString(shape) +
           " of " + dtype.canonical + " needs " + std::to_string(needed);
  }
  return "";
}

const Value& Require(const Value& map, const char* key, const char* who) {
  const Value* v = map.Find(key);
  if (v == nullptr) throw DecodeError(std::string(who) + ": missing key '" + key + "'");
  return *v;
}

double HalfToDouble(std::uint16_t h) {
  const int sign = (h >> 15) != 0 ? -1 : 1;
  const int exponent = (h >> 10) & 0x1f;
  const int mantissa = h & 0x3ff;
  if (exponent == 0) return sign * std::ldexp(static_cast<double>(mantissa), -24);
  if (exponent == 31) {
    return mantissa == 0 ? sign * std::numeric_limits<double>::infinity()
                         : std::numeric_limits<double>::quiet_NaN();
  }
  return sign * std::ldexp(static_cast<double>(mantissa | 0x400), exponent - 25);
}

template <typename T>
void AppendAs(const std::string& data, std::vector<double>& out) {
  const std::size_t n = data.size() / sizeof(T);
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    T x;
    std::memcpy(&x, data.data() + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<double>(x));
  }
}

}  // namespace

std::string ShapeString(const std::vector<std::int64_t>& shape) {
  std::string out = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(shape[i]);
  }
  return out + "]";
}

std::size_t NdArray::size() const {
  std::size_t count = 1;
  for (const std::int64_t dim : shape) count *= dim > 0 ? static_cast<std::size_t>(dim) : 0;
  return count;
}

std::size_t DtypeItemSize(std::string_view dtype) {
  Dtype parsed;
  std::string error;
  if (!ParseDtype(dtype, parsed, error)) throw DecodeError("ndarray: " + error);
  return parsed.itemsize;
}

Value EncodeNdArray(const NdArray& array) {
  Dtype dtype;
  std::string error;
  if (!ParseDtype(array.dtype, dtype, error)) throw std::invalid_argument("ndarray: " + error);
  error = CheckLayout(dtype, array.shape, array.data.size());
  if (!error.empty()) throw std::invalid_argument("ndarray: " + error);
  std::vector<Value> shape;
  shape.reserve(array.shape.size());
  for (const std::int64_t dim : array.shape) shape.push_back(Value::Int(dim));
  std::vector<std::pair<Value, Value>> entries;
  entries.reserve(4);
  entries.emplace_back(Value::Bin("__ndarray__"), Value::Bool(true));
  entries.emplace_back(Value::Bin("data"), Value::Bin(array.data));
  entries.emplace_back(Value::Bin("dtype"), Value::Str(dtype.canonical));
  entries.emplace_back(Value::Bin("shape"), Value::Array(std::move(shape)));
  return Value::Map(std::move(entries));
}

bool IsNdArray(const Value& value) { return value.Find("__ndarray__") != nullptr; }

NdArray DecodeNdArray(const Value& value) {
  if (!value.is_map()) throw DecodeError("ndarray: expected a map, got " + value.TypeName());
  const Value& data = Require(value, "data", "ndarray");
  const Value& dtype_value = Require(value, "dtype", "ndarray");
  const Value& shape_value = Require(value, "shape", "ndarray");
  if (!data.is_bin()) throw DecodeError("ndarray: 'data' must be bin, got " + data.TypeName());
  if (!dtype_value.is_str()) {
    throw DecodeError("ndarray: 'dtype' must be str, got " + dtype_value.TypeName());
  }
  if (!shape_value.is_array()) {
    throw DecodeError("ndarray: 'shape' must be an array of ints, got " + shape_value.TypeName());
  }
  Dtype dtype;
  std::string error;
  if (!ParseDtype(dtype_value.as_str(), dtype, error)) throw DecodeError("ndarray: " + error);
  NdArray array;
  const auto& dims = shape_value.as_array();
  array.shape.reserve(dims.size());
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (!dims[i].is_int() || dims[i].is_uint64()) {
      throw DecodeError("ndarray: shape element " + std::to_string(i) + " must be int, got " +
                        dims[i].DebugString());
    }
    array.shape.push_back(dims[i].as_int());
  }
  error = CheckLayout(dtype, array.shape, data.as_bin().size());
  if (!error.empty()) throw DecodeError("ndarray: " + error);
  array.dtype = dtype.canonical;
  array.data = data.as_bin();
  return array;
}

std::vector<double> NdArrayToDoubles(const NdArray& array) {
  Dtype dtype;
  std::string error;
  if (!ParseDtype(array.dtype, dtype, error)) throw DecodeError("ndarray: " + error);
  if (dtype.kind == 'b') {
    throw DecodeError("ndarray: dtype " + dtype.canonical + " is not numeric");
  }
  if (array.data.size() % dtype.itemsize != 0) {
    throw DecodeError("ndarray: data has " + std::to_string(array.data.size()) +
                      " bytes, not a multiple of " + std::to_string(dtype.itemsize) + " for " +
                      dtype.canonical);
  }
  std::vector<double> out;
  const std::string& d = array.data;
  switch (dtype.kind) {
    case 'u':
      switch (dtype.itemsize) {
        case 1:
          AppendAs<std::uint8_t>(d, out);
          break;
        case 2:
          AppendAs<std::uint16_t>(d, out);
          break;
        case 4:
          AppendAs<std::uint32_t>(d, out);
          break;
        default:
          AppendAs<std::uint64_t>(d, out);
          break;
      }
      break;
    case 'i':
      switch (dtype.itemsize) {
        case 1:
          AppendAs<std::int8_t>(d, out);
          break;
        case 2:
          AppendAs<std::int16_t>(d, out);
          break;
        case 4:
          AppendAs<std::int32_t>(d, out);
          break;
        default:
          AppendAs<std::int64_t>(d, out);
          break;
      }
      break;
    default:  // 'f'
      switch (dtype.itemsize) {
        case 2: {
          const std::size_t n = d.size() / 2;
          out.reserve(n);
          for (std::size_t i = 0; i < n; ++i) {
            std::uint16_t h;
            std::memcpy(&h, d.data() + 2 * i, 2);
            out.push_back(HalfToDouble(h));
          }
          break;
        }
        case 4:
          AppendAs<float>(d, out);
          break;
        default:
          AppendAs<double>(d, out);
          break;
      }
      break;
  }
  return out;
}

bool IsNpGeneric(const Value& value) { return value.Find("__npgeneric__") != nullptr; }

Value DecodeNpGeneric(const Value& value) {
  if (!value.is_map()) throw DecodeError("npgeneric: expected a map, got " + value.TypeName());
  const Value& data = Require(value, "data", "npgeneric");
  const Value& dtype_value = Require(value, "dtype", "npgeneric");
  if (!dtype_value.is_str()) {
    throw DecodeError("npgeneric: 'dtype' must be str, got " + dtype_value.TypeName());
  }
  Dtype dtype;
  std::string error;
  if (!ParseDtype(dtype_value.as_str(), dtype, error)) throw DecodeError("npgeneric: " + error);
  auto mismatch = [&] {
    return DecodeError("npgeneric: data " + data.DebugString() + " does not match dtype " +
                       dtype.canonical);
  };
  switch (dtype.kind) {
    case 'b':
      if (!data.is_bool()) throw mismatch();
      return data;
    case 'u':
    case 'i':
      if (data.is_int()) return data;
      if (data.is_float()) {
        const double x = data.as_number();
        if (std::trunc(x) == x && std::abs(x) < 9.2e18)
          return Value::Int(static_cast<std::int64_t>(x));
      }
      throw mismatch();
    default:
      if (!data.is_number()) throw mismatch();
      return Value::Float(data.as_number());
  }
}

}  // namespace wiser::transport
