#pragma once
// Located, user-facing problems. Loaders and validators collect every problem of an input into
// a Diagnostics list and report them all in one run; nothing here throws.
#include <cstdint>
#include <string>
#include <vector>

namespace haven::core {

struct SourceLocation {
  std::string file;
  std::uint32_t line = 0;    // 1-based; 0 = unknown
  std::uint32_t column = 0;  // 1-based; 0 = unknown
  friend bool operator==(const SourceLocation&, const SourceLocation&) = default;
};

enum class Severity { error, warning, note };

struct Diagnostic {
  Severity severity = Severity::error;
  SourceLocation location;
  std::string message;  // what is wrong and what was expected
  std::string hint;     // e.g. "did you mean 'lidar'?"; empty when none
};

// "file:line:col: error: message (hint)" — the format compilers use, so editors can jump to it.
std::string format(const Diagnostic& diagnostic);

class Diagnostics {
 public:
  void error(SourceLocation where, std::string message, std::string hint = {});
  void warning(SourceLocation where, std::string message, std::string hint = {});
  void note(SourceLocation where, std::string message, std::string hint = {});
  void add(Diagnostic diagnostic);
  void append(const Diagnostics& other);

  bool has_errors() const;
  std::size_t error_count() const;
  std::size_t warning_count() const;
  bool empty() const { return items_.empty(); }
  const std::vector<Diagnostic>& items() const { return items_; }

  // Every diagnostic on its own line, in the order reported.
  std::string format_all() const;

 private:
  std::vector<Diagnostic> items_;
};

}  // namespace haven::core
