// A msgpack document as a plain value tree, and its bounded codec.
//
// Value is what the wire codec speaks: remote policies (openpi and its relatives;
// docs/policies.md, "Wire format") exchange one msgpack document per WebSocket
// frame, and callers build or inspect those documents as Values. A Value owns its
// children; copies are deep. Map entries keep their wire order and their key's type (openpi
// encodes numpy arrays with BIN keys, everything else with STR keys), so
// Pack(Unpack(bytes)) reproduces what a Python peer sent, byte for byte, whenever
// the peer used the shortest encodings (msgpack-python always does).
//
// Unpack is the only entry point for bytes from a peer: it never trusts a length
// before the bytes are there, bounds memory and recursion with UnpackLimits, and
// reports every problem as a DecodeError. Nothing here touches sockets.
//
// Threading: Values are plain data (no shared state); Pack/Unpack are reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace wiser::transport {

// Malformed or unexpected wire data: bad msgpack, a limit exceeded, a value of the
// wrong type, an invalid numpy array. The message names the problem and the bad value.
class DecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Value {
 public:
  enum class Type { kNil, kBool, kInt, kFloat, kStr, kBin, kArray, kMap };

  Value();  // nil
  static Value Nil();
  static Value Bool(bool b);
  static Value Int(std::int64_t i);
  // kInt either way; values above INT64_MAX keep their uint64 (see is_uint64()).
  static Value UInt(std::uint64_t u);
  static Value Float(double d);   // packed as msgpack float64
  static Value Float32(float f);  // packed as msgpack float32
  static Value Str(std::string s);
  static Value Bin(std::string bytes);
  static Value Array(std::vector<Value> items);
  static Value Map(std::vector<std::pair<Value, Value>> entries);

  Type type() const;
  bool is_nil() const { return type() == Type::kNil; }
  bool is_bool() const { return type() == Type::kBool; }
  bool is_int() const { return type() == Type::kInt; }
  bool is_float() const { return type() == Type::kFloat; }
  bool is_number() const { return is_int() || is_float(); }
  bool is_str() const { return type() == Type::kStr; }
  bool is_bin() const { return type() == Type::kBin; }
  bool is_array() const { return type() == Type::kArray; }
  bool is_map() const { return type() == Type::kMap; }
  // An integer above INT64_MAX (only reachable through UInt or the wire).
  bool is_uint64() const;
  // A float that packs as msgpack float32.
  bool is_float32() const;

  // Accessors throw DecodeError naming the expected and the actual type
  // ("expected str, got map").
  bool as_bool() const;
  // Also throws when the integer is above INT64_MAX.
  std::int64_t as_int() const;
  // Throws for negative integers.
  std::uint64_t as_uint64() const;
  // An int or a float, as double (integers beyond 2^53 round).
  double as_number() const;
  const std::string& as_str() const;
  const std::string& as_bin() const;
  const std::vector<Value>& as_array() const;
  const std::vector<std::pair<Value, Value>>& as_map() const;
  // In-place access for builders; throw DecodeError like the accessors above.
  std::vector<Value>& mutable_array();
  std::vector<std::pair<Value, Value>>& mutable_map();

  // The value of the first map entry whose key is a str or a bin equal to `key`;
  // nullptr if there is none or this is not a map. Linear in the map's size.
  const Value* Find(std::string_view key) const;

  // Map builder: appends (Str(key), v) and returns *this for chaining. It does not
  // replace an existing entry. Throws std::logic_error if this is not a map.
  Value& Set(std::string key, Value v);

  // "nil", "bool", "int", "float", "str", "bin", "array", "map".
  static const char* TypeName(Type type);
  std::string TypeName() const;

  // A short JSON-like rendering for messages and test output; bin shows its size
  // only, long strings and containers are elided.
  std::string DebugString() const;

  // Deep equality: same types, same values, same float width, same entry order.
  friend bool operator==(const Value& a, const Value& b);

 private:
  // Alternative indices; str and bin are both std::string.
  enum Index : std::size_t {
    kNilIndex,
    kBoolIndex,
    kInt64Index,
    kUInt64Index,
    kFloat64Index,
    kFloat32Index,
    kStrIndex,
    kBinIndex,
    kArrayIndex,
    kMapIndex
  };
  using Storage =
      std::variant<std::monostate, bool, std::int64_t, std::uint64_t, double, float, std::string,
                   std::string, std::vector<Value>, std::vector<std::pair<Value, Value>>>;

  [[noreturn]] void ThrowType(Type expected) const;
  void AppendDebug(std::string& out, int depth) const;

  Storage storage_;
};

// Bounds for Unpack, so that a peer cannot make us allocate or recurse without limit.
struct UnpackLimits {
  std::size_t max_bytes = 64 << 20;  // whole document
  // Nested containers: a scalar document has depth 0, {"a": [1]} has depth 2.
  // Keep it modest: Pack, DebugString and ~Value recurse once per level.
  std::size_t max_depth = 32;
  std::size_t max_container = 1 << 20;  // elements of one array / entries of one map
};

// Serializes with the shortest integer encodings, str8 for short strings and bin
// for Bin, like msgpack-python with use_bin_type=True. Throws std::invalid_argument
// for a str, bin or container beyond msgpack's 2^32 - 1 limit.
std::string Pack(const Value& value);

// Parses exactly one document that must span all of `bytes`. Throws DecodeError:
//   "msgpack: empty input"
//   "msgpack: document truncated at byte N of M" (M: the input's size; N: where the
//       first incomplete piece starts: a length field or body cut short, or M when
//       a container lacks elements)
//   "msgpack: K trailing bytes after the document (it ends at byte N of M)"
//   "msgpack: document of N bytes exceeds max_bytes M", "... exceeds max_depth ...",
//   "msgpack: array of N elements exceeds max_container M" (likewise map)
//   "msgpack: ext type T is not supported" and "msgpack: invalid byte 0xc1 at byte N".
Value Unpack(std::string_view bytes, const UnpackLimits& limits = {});

}  // namespace wiser::transport
