#include "haven/core/diagnostic.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace haven::core {

namespace {
const char* severity_name(Severity s) {
  switch (s) {
    case Severity::error: return "error";
    case Severity::warning: return "warning";
    case Severity::note: return "note";
  }
  return "error";
}
}  // namespace

std::string format(const Diagnostic& d) {
  std::string where = d.location.file.empty() ? std::string("<input>") : d.location.file;
  if (d.location.line > 0) {
    where += fmt::format(":{}", d.location.line);
    if (d.location.column > 0) where += fmt::format(":{}", d.location.column);
  }
  std::string out = fmt::format("{}: {}: {}", where, severity_name(d.severity), d.message);
  if (!d.hint.empty()) out += fmt::format(" ({})", d.hint);
  return out;
}

void Diagnostics::error(SourceLocation where, std::string message, std::string hint) {
  items_.push_back({Severity::error, std::move(where), std::move(message), std::move(hint)});
}
void Diagnostics::warning(SourceLocation where, std::string message, std::string hint) {
  items_.push_back({Severity::warning, std::move(where), std::move(message), std::move(hint)});
}
void Diagnostics::note(SourceLocation where, std::string message, std::string hint) {
  items_.push_back({Severity::note, std::move(where), std::move(message), std::move(hint)});
}
void Diagnostics::add(Diagnostic diagnostic) { items_.push_back(std::move(diagnostic)); }
void Diagnostics::append(const Diagnostics& other) {
  items_.insert(items_.end(), other.items_.begin(), other.items_.end());
}

bool Diagnostics::has_errors() const { return error_count() > 0; }
std::size_t Diagnostics::error_count() const {
  return static_cast<std::size_t>(
      std::count_if(items_.begin(), items_.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::error; }));
}
std::size_t Diagnostics::warning_count() const {
  return static_cast<std::size_t>(
      std::count_if(items_.begin(), items_.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::warning; }));
}

std::string Diagnostics::format_all() const {
  std::string out;
  for (const auto& d : items_) {
    out += format(d);
    out += '\n';
  }
  return out;
}

}  // namespace haven::core
