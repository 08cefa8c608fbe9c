#include "policies/transport/msgpack_value.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>

#include <msgpack.hpp>

namespace wiser::transport {

// ---------------------------------------------------------------- Value

Value::Value() = default;
Value Value::Nil() { return Value(); }

Value Value::Bool(bool b) {
  Value v;
  v.storage_.emplace<kBoolIndex>(b);
  return v;
}

Value Value::Int(std::int64_t i) {
  Value v;
  v.storage_.emplace<kInt64Index>(i);
  return v;
}

Value Value::UInt(std::uint64_t u) {
  if (u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    return Int(static_cast<std::int64_t>(u));
  }
  Value v;
  v.storage_.emplace<kUInt64Index>(u);
  return v;
}

Value Value::Float(double d) {
  Value v;
  v.storage_.emplace<kFloat64Index>(d);
  return v;
}

Value Value::Float32(float f) {
  Value v;
  v.storage_.emplace<kFloat32Index>(f);
  return v;
}

Value Value::Str(std::string s) {
  Value v;
  v.storage_.emplace<kStrIndex>(std::move(s));
  return v;
}

Value Value::Bin(std::string bytes) {
  Value v;
  v.storage_.emplace<kBinIndex>(std::move(bytes));
  return v;
}

Value Value::Array(std::vector<Value> items) {
  Value v;
  v.storage_.emplace<kArrayIndex>(std::move(items));
  return v;
}

Value Value::Map(std::vector<std::pair<Value, Value>> entries) {
  Value v;
  v.storage_.emplace<kMapIndex>(std::move(entries));
  return v;
}

Value::Type Value::type() const {
  switch (storage_.index()) {
    case kNilIndex:
      return Type::kNil;
    case kBoolIndex:
      return Type::kBool;
    case kInt64Index:
    case kUInt64Index:
      return Type::kInt;
    case kFloat64Index:
    case kFloat32Index:
      return Type::kFloat;
    case kStrIndex:
      return Type::kStr;
    case kBinIndex:
      return Type::kBin;
    case kArrayIndex:
      return Type::kArray;
    default:
      return Type::kMap;
  }
}

bool Value::is_uint64() const { return storage_.index() == kUInt64Index; }
bool Value::is_float32() const { return storage_.index() == kFloat32Index; }

void Value::ThrowType(Type expected) const {
  throw DecodeError(std::string("expected ") + TypeName(expected) + ", got " + TypeName());
}

bool Value::as_bool() const {
  if (storage_.index() != kBoolIndex) ThrowType(Type::kBool);
  return std::get<kBoolIndex>(storage_);
}

std::int64_t Value::as_int() const {
  if (storage_.index() == kUInt64Index) {
    throw DecodeError("int " + std::to_string(std::get<kUInt64Index>(storage_)) +
                      " does not fit int64");
  }
  if (storage_.index() != kInt64Index) ThrowType(Type::kInt);
  return std::get<kInt64Index>(storage_);
}

std::uint64_t Value::as_uint64() const {
  if (storage_.index() == kUInt64Index) return std::get<kUInt64Index>(storage_);
  const std::int64_t i = as_int();
  if (i < 0) throw DecodeError("expected a non-negative int, got " + std::to_string(i));
  return static_cast<std::uint64_t>(i);
}

double Value::as_number() const {
  switch (storage_.index()) {
    case kInt64Index:
      return static_cast<double>(std::get<kInt64Index>(storage_));
    case kUInt64Index:
      return static_cast<double>(std::get<kUInt64Index>(storage_));
    case kFloat64Index:
      return std::get<kFloat64Index>(storage_);
    case kFloat32Index:
      return std::get<kFloat32Index>(storage_);
    default:
      throw DecodeError("expected int or float, got " + TypeName());
  }
}

const std::string& Value::as_str() const {
  if (storage_.index() != kStrIndex) ThrowType(Type::kStr);
  return std::get<kStrIndex>(storage_);
}

const std::string& Value::as_bin() const {
  if (storage_.index() != kBinIndex) ThrowType(Type::kBin);
  return std::get<kBinIndex>(storage_);
}

const std::vector<Value>& Value::as_array() const {
  if (storage_.index() != kArrayIndex) ThrowType(Type::kArray);
  return std::get<kArrayIndex>(storage_);
}

const std::vector<std::pair<Value, Value>>& Value::as_map() const {
  if (storage_.index() != kMapIndex) ThrowType(Type::kMap);
  return std::get<kMapIndex>(storage_);
}

std::vector<Value>& Value::mutable_array() {
  if (storage_.index() != kArrayIndex) ThrowType(Type::kArray);
  return std::get<kArrayIndex>(storage_);
}

std::vector<std::pair<Value, Value>>& Value::mutable_map() {
  if (storage_.index() != kMapIndex) ThrowType(Type::kMap);
  return std::get<kMapIndex>(storage_);
}

const Value* Value::Find(std::string_view key) const {
  if (storage_.index() != kMapIndex) return nullptr;
  for (const auto& [k, v] : std::get<kMapIndex>(storage_)) {
    const std::size_t index = k.storage_.index();
    if (index == kStrIndex && std::get<kStrIndex>(k.storage_) == key) return &v;
    if (index == kBinIndex && std::get<kBinIndex>(k.storage_) == key) return &v;
  }
  return nullptr;
}

Value& Value::Set(std::string key, Value v) {
  if (storage_.index() != kMapIndex) {
    throw std::logic_error("Value::Set(\"" + key + "\"): not a map but " + TypeName());
  }
  std::get<kMapIndex>(storage_).emplace_back(Str(std::move(key)), std::move(v));
  return *this;
}

const char* Value::TypeName(Type type) {
  switch (type) {
    case Type::kNil:
      return "nil";
    case Type::kBool:
      return "bool";
    case Type::kInt:
      return "int";
    case Type::kFloat:
      return "float";
    case Type::kStr:
      return "str";
    case Type::kBin:
      return "bin";
    case Type::kArray:
      return "array";
    case Type::kMap:
      return "map";
  }
  return "?";
}

std::string Value::TypeName() const { return TypeName(type()); }

bool operator==(const Value& a, const Value& b) {
  // std::variant's == compares the index first, then the alternative; doubles
  // compare by value (NaN != NaN, like everywhere else).
  return a.storage_ == b.storage_;
}

std::string Value::DebugString() const {
  std::string out;
  AppendDebug(out, 0);
  return out;
}

void Value::AppendDebug(std::string& out, int depth) const {
  constexpr std::size_t kMaxItems = 16;
  constexpr std::size_t kMaxChars = 64;
  char buffer[64];
  switch (storage_.index()) {
    case kNilIndex:
      out += "nil";
      return;
    case kBoolIndex:
      out += std::get<kBoolIndex>(storage_) ? "true" : "false";
      return;
    case kInt64Index:
      out += std::to_string(std::get<kInt64Index>(storage_));
      return;
    case kUInt64Index:
      out += std::to_string(std::get<kUInt64Index>(storage_));
      return;
    case kFloat64Index:
      std::snprintf(buffer, sizeof(buffer), "%.17g", std::get<kFloat64Index>(storage_));
      out += buffer;
      return;
    case kFloat32Index:
      std::snprintf(buffer, sizeof(buffer), "%.9gf", std::get<kFloat32Index>(storage_));
      out += buffer;
      return;
    case kStrIndex: {
      const std::string& s = std::get<kStrIndex>(storage_);
      out += '"';
      out += s.substr(0, kMaxChars);
      if (s.size() > kMaxChars) out += "...";
      out += '"';
      return;
    }
    case kBinIndex:
      out += "bin[" + std::to_string(std::get<kBinIndex>(storage_).size()) + "]";
      return;
    case kArrayIndex: {
      const auto& items = std::get<kArrayIndex>(storage_);
      out += '[';
      for (std::size_t i = 0; i < items.size(); ++i) {
        if (i > 0) out += ", ";
        if (i == kMaxItems || depth >= 8) {
          out += "... (" + std::to_string(items.size()) + " items)";
          break;
        }
        items[i].AppendDebug(out, depth + 1);
      }
      out += ']';
      return;
    }
    default: {
      const auto& entries = std::get<kMapIndex>(storage_);
      out += '{';
      for (std::size_t i = 0; i < entries.size(); ++i) {
        if (i > 0) out += ", ";
        if (i == kMaxItems || depth >= 8) {
          out += "... (" + std::to_string(entries.size()) + " entries)";
          break;
        }
        if (entries[i].first.is_bin()) {
          // openpi's bin keys are text; show them as b"..." rather than bin[n].
          out += "b\"" + entries[i].first.as_bin().substr(0, kMaxChars) + "\"";
        } else {
          entries[i].first.AppendDebug(out, depth + 1);
        }
        out += ": ";
        entries[i].second.AppendDebug(out, depth + 1);
      }
      out += '}';
      return;
    }
  }
}

// ---------------------------------------------------------------- Pack

namespace {

using Packer = msgpack::packer<msgpack::sbuffer>;

std::uint32_t CheckedLength(std::size_t n, const char* what) {
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument(std::string("msgpack: ") + what + " of " + std::to_string(n) +
                                " exceeds the format's limit of 2^32 - 1");
  }
  return static_cast<std::uint32_t>(n);
}

// msgpack-c 4.1 (Debian 12) packs a float with an integral value as an int
// (1.0 -> 0x01), which Python would decode as int 1. Floats keep their type on
// the wire here, like msgpack-python writes them: big-endian IEEE after 0xca/0xcb.
void PackFloat(msgpack::sbuffer& buffer, const Value& v) {
  char bytes[9];
  std::size_t size = 0;
  std::uint64_t bits = 0;
  if (v.is_float32()) {
    const float f = static_cast<float>(v.as_number());
    std::uint32_t b32;
    std::memcpy(&b32, &f, 4);
    bytes[0] = static_cast<char>(0xca);
    bits = b32;
    size = 4;
  } else {
    const double d = v.as_number();
    std::memcpy(&bits, &d, 8);
    bytes[0] = static_cast<char>(0xcb);
    size = 8;
  }
  for (std::size_t i = 0; i < size; ++i) {
    bytes[1 + i] = static_cast<char>((bits >> (8 * (size - 1 - i))) & 0xff);
  }
  buffer.write(bytes, 1 + size);
}

void PackInto(msgpack::sbuffer& buffer, Packer& packer, const Value& v) {
  switch (v.type()) {
    case Value::Type::kNil:
      packer.pack_nil();
      return;
    case Value::Type::kBool:
      if (v.as_bool()) {
        packer.pack_true();
      } else {
        packer.pack_false();
      }
      return;
    case Value::Type::kInt:
      if (v.is_uint64()) {
        packer.pack_uint64(v.as_uint64());
      } else {
        packer.pack_int64(v.as_int());  // picks the shortest encoding
      }
      return;
    case Value::Type::kFloat:
      PackFloat(buffer, v);  // the packer writes straight into `buffer`, unbuffered
      return;
    case Value::Type::kStr: {
      const std::string& s = v.as_str();
      packer.pack_str(CheckedLength(s.size(), "str bytes"));
      packer.pack_str_body(s.data(), static_cast<std::uint32_t>(s.size()));
      return;
    }
    case Value::Type::kBin: {
      const std::string& b = v.as_bin();
      packer.pack_bin(CheckedLength(b.size(), "bin bytes"));
      packer.pack_bin_body(b.data(), static_cast<std::uint32_t>(b.size()));
      return;
    }
    case Value::Type::kArray: {
      const auto& items = v.as_array();
      packer.pack_array(CheckedLength(items.size(), "array elements"));
      for (const Value& item : items) PackInto(buffer, packer, item);
      return;
    }
    case Value::Type::kMap: {
      const auto& entries = v.as_map();
      packer.pack_map(CheckedLength(entries.size(), "map entries"));
      for (const auto& [key, value] : entries) {
        PackInto(buffer, packer, key);
        PackInto(buffer, packer, value);
      }
      return;
    }
  }
}

}  // namespace

std::string Pack(const Value& value) {
  msgpack::sbuffer buffer;
  Packer packer(buffer);
  PackInto(buffer, packer, value);
  return std::string(buffer.data(), buffer.size());
}

// ---------------------------------------------------------------- Unpack

namespace {

// A msgpack-c visitor (the v2+ parse API) that builds the Value tree directly.
// msgpack::unpack would first build msgpack::object trees in a zone that it sizes
// from each container's declared length before any element has arrived (a few
// hundred bytes of nested headers could reserve gigabytes), and its exceptions
// carry no position. Here every declared length is checked against the limits, and
// reservations are capped by the bytes the input actually has.
class TreeBuilder {
 public:
  TreeBuilder(std::size_t input_size, const UnpackLimits& limits, Value& root)
      : input_size_(input_size), limits_(limits), reserve_budget_(input_size) {
    slots_.push_back(&root);
  }

  bool visit_nil() {
    *slots_.back() = Value::Nil();
    return true;
  }
  bool visit_boolean(bool v) {
    *slots_.back() = Value::Bool(v);
    return true;
  }
  bool visit_positive_integer(std::uint64_t v) {
    *slots_.back() = Value::UInt(v);
    return true;
  }
  bool visit_negative_integer(std::int64_t v) {
    *slots_.back() = Value::Int(v);
    return true;
  }
  bool visit_float32(float v) {
    *slots_.back() = Value::Float32(v);
    return true;
  }
  bool visit_float64(double v) {
    *slots_.back() = Value::Float(v);
    return true;
  }
  bool visit_str(const char* v, std::uint32_t size) {
    *slots_.back() = Value::Str(std::string(v == nullptr ? "" : v, size));
    return true;
  }
  bool visit_bin(const char* v, std::uint32_t size) {
    *slots_.back() = Value::Bin(std::string(v == nullptr ? "" : v, size));
    return true;
  }
  bool visit_ext(const char* v, std::uint32_t size) {
    const int ext_type = (v != nullptr && size > 0) ? static_cast<signed char>(v[0]) : 0;
    throw DecodeError("msgpack: ext type " + std::to_string(ext_type) +
                      " is not supported (openpi peers send none)");
  }

  bool start_array(std::uint32_t n) {
    Enter("array", n, "elements");
    std::vector<Value> items;
    items.reserve(Reserve(n));
    *slots_.back() = Value::Array(std::move(items));
    arrays_.push_back(&slots_.back()->mutable_array());
    return true;
  }
  bool start_array_item() {
    std::vector<Value>& items = *arrays_.back();
    items.emplace_back();
    slots_.push_back(&items.back());
    return true;
  }
  bool end_array_item() {
    slots_.pop_back();
    return true;
  }
  bool end_array() {
    arrays_.pop_back();
    --depth_;
    return true;
  }

  bool start_map(std::uint32_t n) {
    Enter("map", n, "entries");
    std::vector<std::pair<Value, Value>> entries;
    entries.reserve(Reserve(n));
    *slots_.back() = Value::Map(std::move(entries));
    maps_.push_back(&slots_.back()->mutable_map());
    return true;
  }
  bool start_map_key() {
    auto& entries = *maps_.back();
    entries.emplace_back();
    slots_.push_back(&entries.back().first);
    return true;
  }
  bool end_map_key() {
    slots_.pop_back();
    return true;
  }
  bool start_map_value() {
    slots_.push_back(&maps_.back()->back().second);
    return true;
  }
  bool end_map_value() {
    slots_.pop_back();
    return true;
  }
  bool end_map() {
    maps_.pop_back();
    --depth_;
    return true;
  }

  void parse_error(std::size_t /*parsed_offset*/, std::size_t error_offset) {
    char byte[8] = "?";
    if (error_offset < input_size_) {
      std::snprintf(byte, sizeof(byte), "0x%02x",
                    static_cast<unsigned>(static_cast<unsigned char>(data_[error_offset])));
    }
    throw DecodeError(std::string("msgpack: invalid byte ") + byte + " at byte " +
                      std::to_string(error_offset) + " of " + std::to_string(input_size_));
  }
  void insufficient_bytes(std::size_t /*parsed_offset*/, std::size_t error_offset) {
    throw DecodeError("msgpack: document truncated at byte " + std::to_string(error_offset) +
                      " of " + std::to_string(input_size_));
  }
  bool referenced() const { return false; }
  void set_referenced(bool /*referenced*/) {}

  void set_data(const char* data) { data_ = data; }

 private:
  void Enter(const char* what, std::uint32_t n, const char* unit) {
    if (n > limits_.max_container) {
      throw DecodeError(std::string("msgpack: ") + what + " of " + std::to_string(n) + " " + unit +
                        " exceeds max_container " + std::to_string(limits_.max_container));
    }
    if (++depth_ > limits_.max_depth) {
      throw DecodeError("msgpack: nesting depth " + std::to_string(depth_) + " exceeds max_depth " +
                        std::to_string(limits_.max_depth));
    }
  }

  // Each element takes at least one input byte, so all open containers together
  // never need to reserve more slots than the input has bytes; beyond that the
  // vectors grow as elements actually arrive.
  std::size_t Reserve(std::uint32_t n) {
    const std::size_t k = std::min<std::size_t>(n, reserve_budget_);
    reserve_budget_ -= k;
    return k;
  }

  const char* data_ = nullptr;
  std::size_t input_size_;
  const UnpackLimits& limits_;
  std::size_t reserve_budget_;
  std::size_t depth_ = 0;
  // The value being filled is slots_.back(); its parents' element vectors do not
  // grow while it is open, so the pointers stay valid.
  std::vector<Value*> slots_;
  std::vector<std::vector<Value>*> arrays_;
  std::vector<std::vector<std::pair<Value, Value>>*> maps_;
};

}  // namespace

Value Unpack(std::string_view bytes, const UnpackLimits& limits) {
  if (bytes.empty()) throw DecodeError("msgpack: empty input");
  if (bytes.size() > limits.max_bytes) {
    throw DecodeError("msgpack: document of " + std::to_string(bytes.size()) +
                      " bytes exceeds max_bytes " + std::to_string(limits.max_bytes));
  }
  Value root;
  TreeBuilder builder(bytes.size(), limits, root);
  builder.set_data(bytes.data());
  std::size_t offset = 0;
  bool complete = false;
  try {
    complete = msgpack::parse(bytes.data(), bytes.size(), offset, builder);
  } catch (const DecodeError&) {
    throw;
  } catch (const std::exception& e) {
    // msgpack-c's own size checks (e.g. an ext32 length of 2^32 - 1).
    throw DecodeError(std::string("msgpack: ") + e.what());
  }
  if (!complete) {
    // The visitor throws for every failure it is told about; this is a fallback.
    throw DecodeError("msgpack: document truncated at byte " + std::to_string(offset) + " of " +
                      std::to_string(bytes.size()));
  }
  if (offset < bytes.size()) {
    const std::size_t extra = bytes.size() - offset;
    throw DecodeError("msgpack: " + std::to_string(extra) +
                      (extra == 1 ? " trailing byte" : " trailing bytes") +
                      " after the document (it ends at byte " + std::to_string(offset) + " of " +
                      std::to_string(bytes.size()) + ")");
  }
  return root;
}

}  // namespace wiser::transport
