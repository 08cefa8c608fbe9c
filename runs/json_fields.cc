#include "runs/json_fields.h"

#include <cmath>
#include <limits>

namespace wiser::runs {

std::string CanonicalJson(const nlohmann::json& value) {
  return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string PrettyJson(const nlohmann::json& value) {
  return value.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::vector<std::string> JsonDifferences(const nlohmann::json& a, const nlohmann::json& b,
                                         const std::string& prefix) {
  std::vector<std::string> out;
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.items()) keys.insert(k);
    for (const auto& [k, v] : b.items()) keys.insert(k);
    for (const std::string& k : keys) {
      const std::string path = prefix.empty() ? k : prefix + "." + k;
      if (!a.contains(k)) {
        out.push_back(path + ": (absent) vs " + CanonicalJson(b[k]));
      } else if (!b.contains(k)) {
        out.push_back(path + ": " + CanonicalJson(a[k]) + " vs (absent)");
      } else {
        for (auto& d : JsonDifferences(a[k], b[k], path)) out.push_back(std::move(d));
      }
    }
  } else if (a != b) {
    out.push_back((prefix.empty() ? "value" : prefix) + ": " + CanonicalJson(a) + " vs " +
                  CanonicalJson(b));
  }
  return out;
}

FieldReader::FieldReader(const nlohmann::json& object, std::string where)
    : object_(object), where_(std::move(where)) {
  if (!object_.is_object()) {
    Fail("expected a JSON object, got " + CanonicalJson(object_).substr(0, 200));
  }
}

bool FieldReader::Has(const char* key) const {
  const auto it = object_.find(key);
  return it != object_.end() && !it->is_null();
}

const nlohmann::json& FieldReader::Find(const char* key) const {
  const auto it = object_.find(key);
  if (it == object_.end()) Fail("no '" + std::string(key) + "'");
  return *it;
}

double FieldReader::Number(const char* key, double fallback) const {
  const auto it = object_.find(key);
  if (it == object_.end()) return fallback;
  if (it->is_null()) return std::numeric_limits<double>::quiet_NaN();
  return Convert<double>(key, *it);
}

const nlohmann::json& FieldReader::Raw(const char* key) const {
  static const nlohmann::json kEmpty = nlohmann::json::object();
  const auto it = object_.find(key);
  return it == object_.end() ? kEmpty : *it;
}

FieldReader FieldReader::Object(const char* key) const {
  return FieldReader(Find(key), where_ + " " + key);
}

nlohmann::json FieldReader::Rest(const std::set<std::string>& known) const {
  nlohmann::json rest = nlohmann::json::object();
  for (const auto& [k, v] : object_.items()) {
    if (!known.count(k)) rest[k] = v;
  }
  return rest;
}

void FieldReader::Fail(const std::string& message) const {
  throw std::runtime_error(where_ + ": " + message);
}

void AddRest(const nlohmann::json& rest, nlohmann::json* out) {
  if (!rest.is_object()) return;
  for (const auto& [k, v] : rest.items()) {
    if (!out->contains(k)) (*out)[k] = v;
  }
}

}  // namespace wiser::runs
