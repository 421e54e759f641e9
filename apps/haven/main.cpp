// haven — model-based fault diagnosis and contingency planning for autonomous aircraft.
#include <algorithm>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "apps/haven/command.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "haven: diagnose faults, fly active diagnosis, and plan the least intrusive safe "
      "contingency for an autonomous aircraft"};
  app.set_version_flag("--version", std::string("haven ") + HAVEN_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);

  std::vector<haven::app::CommandSpec> commands = haven::app::registered_commands();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  haven::app::Action action;
  for (const auto& spec : commands) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.summary);
    spec.setup(*sub, action);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 returns 0 for --help/--version; every real parse error is a usage error: exit 2.
    return code == 0 ? 0 : 2;
  }
  if (!action) {
    fmt::print(stderr, "haven: nothing to do (see haven --help)\n");
    return 2;
  }
  try {
    return action();
  } catch (const std::exception& e) {
    // Library code does not throw; this is the last guard so that a bug is an error, not a crash.
    fmt::print(stderr, "haven: internal error: {}\n", e.what());
    return 2;
  }
}
