#pragma once
// The registry of `haven` subcommands. Each subcommand lives in its own file and registers
// itself at static-initialisation time:
//
//   namespace {
//   const bool kRegistered = haven::app::register_command(
//       "diagnose", "Diagnose from test results", [](CLI::App& cmd, haven::app::Action& action) {
//         auto opts = std::make_shared<Options>();
//         cmd.add_option("--model", opts->model, "...")->required();
//         cmd.callback([&action, opts] { action = [opts] { return run(*opts); }; });
//       });
//   }
//
// The callback only chooses the action; main runs it after parsing, and its return value is the
// exit code (0 ok, 1 judged bad, 2 unreadable input or usage error).
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "haven/core/error.hpp"

namespace haven::app {

using Action = std::function<int()>;
using Setup = std::function<void(CLI::App& command, Action& action)>;

struct CommandSpec {
  std::string name;
  std::string summary;
  Setup setup;
};

bool register_command(std::string name, std::string summary, Setup setup);
const std::vector<CommandSpec>& registered_commands();

// Prints an error (and each of its located details) to stderr and returns its exit code.
int report(const core::Error& error);

// Writes `content` to `path` atomically, or to stdout when path is "-". Returns 0 or reports.
int write_output(const std::string& path, std::string_view content);

// Seconds on the monotonic clock. The commands are the edge that owns the clock; the core gets
// it only as a function (a planner deadline, a campaign's wall time).
double steady_clock_s();

}  // namespace haven::app
