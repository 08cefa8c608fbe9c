#include "policies/transport/value_json.h"

#include "policies/transport/ndarray.h"

namespace wiser::transport {

nlohmann::json ValueToJson(const Value& v) {
  switch (v.type()) {
    case Value::Type::kNil:
      return nullptr;
    case Value::Type::kBool:
      return v.as_bool();
    case Value::Type::kInt:
      return v.as_int();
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

}  // namespace wiser::transport
