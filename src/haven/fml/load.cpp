#include "haven/fml/load.hpp"

#include <fmt/format.h>

#include "haven/core/file.hpp"
#include "haven/fml/compiled_json.hpp"

namespace haven::fml {

core::Result<Compilation> load_model_text(std::string_view text, const std::string& file_name,
                                          core::Diagnostics* warnings,
                                          const IncludeReader& read_include) {
  core::Diagnostics diagnostics;
  auto decl = parse_model(text, file_name, diagnostics, read_include);
  if (!decl) return std::unexpected(decl.error());
  if (diagnostics.has_errors()) {
    return core::fail(
        core::ErrorKind::invalid,
        fmt::format("{}: invalid model: {} error(s)", file_name, diagnostics.error_count()),
        diagnostics);
  }
  auto compiled = compile(*decl, diagnostics);
  if (!compiled) return compiled;
  if (warnings) warnings->append(diagnostics);
  return compiled;
}

core::Result<Compilation> load_model_file(const std::filesystem::path& path,
                                          core::Diagnostics* warnings) {
  auto text = core::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return load_model_text(*text, path.string(), warnings);
}

core::Result<CompiledModel> load_compiled_model(const std::filesystem::path& path,
                                                core::Diagnostics* warnings) {
  auto text = core::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  if (looks_like_compiled_json(*text)) return compiled_model_from_json(*text, path.string());
  auto compiled = load_model_text(*text, path.string(), warnings);
  if (!compiled) return std::unexpected(compiled.error());
  return std::move(compiled->model);
}

}  // namespace haven::fml
