// Typed access to the JSON of run folders: read a field of an object by name,
// with errors that name where the object came from, the field and what was
// wrong ("run 'x': episodes.jsonl line 3: 'index' has the wrong type: "a"");
// and the canonical text and field-by-field comparison of JSON values.
// FieldReader holds a reference to the object it reads: keep it alive.
#pragma once

#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wiser::runs {

// Canonical JSON text: sorted keys (nlohmann's default), invalid UTF-8 from
// policies replaced, no spaces.
std::string CanonicalJson(const nlohmann::json& value);

// Canonical JSON for files people read: 2-space indent, sorted keys, newline.
std::string PrettyJson(const nlohmann::json& value);

// Lists the keys of `a` that differ from `b` ("replan_steps_flag: 20 vs 10"),
// recursively (a.b.c), prefixed with `prefix` and a dot when given; empty if
// equal.
std::vector<std::string> JsonDifferences(const nlohmann::json& a, const nlohmann::json& b,
                                         const std::string& prefix = "");

class FieldReader {
 public:
  // Throws std::runtime_error "<where>: expected a JSON object, got ..."
  // unless `object` is one.
  FieldReader(const nlohmann::json& object, std::string where);

  const std::string& where() const { return where_; }
  bool Has(const char* key) const;  // present and not null

  // The field converted to T; throws std::runtime_error "<where>: no 'key'"
  // or "<where>: 'key' has the wrong type: <value>".
  template <typename T>
  T Required(const char* key) const {
    return Convert<T>(key, Find(key));
  }
  // The field, or `fallback` when it is absent or null.
  template <typename T>
  T Optional(const char* key, T fallback) const {
    if (!Has(key)) return fallback;
    return Convert<T>(key, object_[key]);
  }
  template <typename T>
  std::optional<T> Maybe(const char* key) const {
    if (!Has(key)) return std::nullopt;
    return Convert<T>(key, object_[key]);
  }
  // A double that may be written as null (nlohmann writes NaN and infinities
  // as null): NaN then.
  double Number(const char* key, double fallback) const;
  // The raw value (an empty object when absent).
  const nlohmann::json& Raw(const char* key) const;
  // A reader of the object-valued field `key` ("<where> key").
  FieldReader Object(const char* key) const;

  // Every key not in `known`: what a newer writer added, kept verbatim so
  // that a rewrite loses nothing.
  nlohmann::json Rest(const std::set<std::string>& known) const;

  // Throws std::runtime_error "<where>: <message>".
  [[noreturn]] void Fail(const std::string& message) const;

 private:
  const nlohmann::json& Find(const char* key) const;
  template <typename T>
  T Convert(const char* key, const nlohmann::json& value) const {
    try {
      return value.get<T>();
    } catch (const nlohmann::json::exception&) {
      Fail("'" + std::string(key) + "' has the wrong type: " + CanonicalJson(value));
    }
  }

  const nlohmann::json& object_;
  std::string where_;
};

// Merges `rest` (from FieldReader::Rest) into `out` without overwriting the
// keys `out` already has.
void AddRest(const nlohmann::json& rest, nlohmann::json* out);

}  // namespace wiser::runs
