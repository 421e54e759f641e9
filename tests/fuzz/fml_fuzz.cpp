// fuzz-depends: fml core
// fuzz-seeds: examples/s1000 examples/s1000/model
// The FML loader, validator and compiler on arbitrary bytes (as YAML), and the compiled-JSON
// reader on the same bytes. Whatever the input: no crash, no sanitizer report, no unbounded
// time; a model that compiles must export and round-trip through JSON unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/fml/compiled_json.hpp"
#include "haven/fml/export.hpp"
#include "haven/fml/load.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  haven::core::Diagnostics warnings;
  // No include reader: the fuzzer must not read files.
  auto compiled =
      haven::fml::load_model_text(text, "fuzz.fml.yaml", &warnings, haven::fml::IncludeReader{});
  if (compiled) {
    const auto& model = compiled->model;
    const std::string json = haven::fml::to_json(model);
    auto back = haven::fml::compiled_model_from_json(json, "fuzz.json");
    if (!back || haven::fml::to_json(*back) != json) std::abort();
    for (std::size_t m = 0; m < model.modes.size(); ++m) {
      (void)haven::fml::dmatrix_csv(model, m);
      (void)haven::fml::dmatrix_text(model, m);
    }
    (void)haven::fml::dot_system(*compiled);
    (void)haven::fml::dot_functions(model);
    (void)haven::fml::model_summary(*compiled);
  } else {
    (void)compiled.error().details.format_all();
  }
  auto json = haven::fml::compiled_model_from_json(text, "fuzz.json");
  if (json) (void)haven::fml::to_json(*json);
  return 0;
}
