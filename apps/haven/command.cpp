#include "apps/haven/command.hpp"

#include <chrono>
#include <cstdio>

#include <fmt/format.h>

#include "haven/core/file.hpp"

namespace haven::app {

namespace {
std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> commands;
  return commands;
}
}  // namespace

bool register_command(std::string name, std::string summary, Setup setup) {
  registry().push_back({std::move(name), std::move(summary), std::move(setup)});
  return true;
}

const std::vector<CommandSpec>& registered_commands() { return registry(); }

int report(const core::Error& error) {
  if (!error.message.empty()) fmt::print(stderr, "haven: {}\n", error.message);
  if (!error.details.empty()) fmt::print(stderr, "{}", error.details.format_all());
  return core::exit_code(error.kind);
}

int write_output(const std::string& path, std::string_view content) {
  if (path == "-") {
    std::fwrite(content.data(), 1, content.size(), stdout);
    return 0;
  }
  if (auto written = core::write_file_atomically(path, content); !written)
    return report(written.error());
  return 0;
}

double steady_clock_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace haven::app
