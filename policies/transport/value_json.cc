#include "policies/transport/value_json.h"

#include <cstdint>

#include "policies/transport/ndarray.h"

namespace wiser::transport {

nlohmann::json ValueToJson(const Value& v) {
  switch (v.type()) {
    case Value::Type::kNil:
      return nullptr;
    case Value::Type::kBool:
      return v.as_bool();
    case Value::Type::kInt:  // above INT64_MAX only as uint64 (as_int would throw)
      return v.is_uint64() ? nlohmann::json(v.as_uint64()) : nlohmann::json(v.as_int());
    case Value::Type::kFloat:
      return v.as_number();
    case Value::Type::kStr:
      return v.as_str();
    case Value::Type::kBin:
      return {{"bin_bytes", v.as_bin().size()}};
    case Value::Type::kArray: {
      nlohmann::json a = nlohmann::json::array();
      for (const Value& e : v.as_array()) a.push_back(ValueToJson(e));
      return a;
    }
    case Value::Type::kMap: {
      if (IsNdArray(v)) {
        try {
          const NdArray a = DecodeNdArray(v);
          return {{"ndarray", a.dtype}, {"shape", a.shape}};
        } catch (const DecodeError& e) {
          return {{"ndarray", "invalid"}, {"error", e.what()}};
        }
      }
      nlohmann::json m = nlohmann::json::object();
      for (const auto& [k, e] : v.as_map()) {
        const std::string key = k.type() == Value::Type::kStr   ? k.as_str()
                                : k.type() == Value::Type::kBin ? k.as_bin()
                                                                : ValueToJson(k).dump();
        m[key] = ValueToJson(e);
      }
      return m;
    }
  }
  return nullptr;
}

Value JsonToValue(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return Value::Nil();
    case nlohmann::json::value_t::boolean:
      return Value::Bool(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return Value::Int(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: {
      const auto u = j.get<std::uint64_t>();
      return u > static_cast<std::uint64_t>(INT64_MAX) ? Value::UInt(u)
                                                        : Value::Int(static_cast<std::int64_t>(u));
    }
    case nlohmann::json::value_t::number_float:
      return Value::Float(j.get<double>());
    case nlohmann::json::value_t::string:
      return Value::Str(j.get<std::string>());
    case nlohmann::json::value_t::binary: {
      const auto& b = j.get_binary();
      return Value::Bin(std::string(b.begin(), b.end()));
    }
    case nlohmann::json::value_t::array: {
      std::vector<Value> items;
      for (const auto& item : j) items.push_back(JsonToValue(item));
      return Value::Array(std::move(items));
    }
    case nlohmann::json::value_t::object: {
      std::vector<std::pair<Value, Value>> entries;
      for (const auto& [key, item] : j.items()) entries.emplace_back(Value::Str(key), JsonToValue(item));
      return Value::Map(std::move(entries));
    }
  }
  return Value::Nil();
}

}  // namespace wiser::transport
