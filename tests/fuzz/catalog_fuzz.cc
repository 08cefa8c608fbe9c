// libFuzzer target: the task catalog loader (tasks::LoadCatalog's parse and
// validation: nlohmann's JSON parser, then ParseCatalog). Every input either
// loads or throws std::runtime_error with a message.
//
// A whole catalog must hold all 24 categories, so small inputs would all stop
// at that check: an input that is one category object (it has a "name" and no
// "categories") replaces the category of that name (else the first) in the
// bundled catalog, which puts the per-category checks within reach of short
// inputs.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "tasks/catalog.h"

namespace {

// The bundled catalog, parsed once; inputs swap a category in and out again.
nlohmann::json& Bundled() {
  static nlohmann::json bundled = [] {
    std::ifstream in(wiser::tasks::BundledCatalogPath());
    return nlohmann::json::parse(in);
  }();
  return bundled;
}

void Load(const nlohmann::json& catalog) {
  try {
    const wiser::tasks::Catalog loaded = wiser::tasks::ParseCatalog(catalog, "fuzz.json");
    (void)loaded.CategoryNames();
  } catch (const std::runtime_error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json input;
  try {
    input = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::parse_error&) {
    return 0;
  }
  if (input.is_object() && input.contains("name") && !input.contains("categories")) {
    nlohmann::json& categories = Bundled()["categories"];
    std::size_t k = 0;
    for (std::size_t i = 0; i < categories.size(); ++i) {
      if (categories[i]["name"] == input["name"]) k = i;
    }
    categories[k].swap(input);
    Load(Bundled());
    categories[k].swap(input);  // the bundled category back
  } else {
    Load(input);
  }
  return 0;
}
