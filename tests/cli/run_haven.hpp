#pragma once
// Runs the built `haven` binary with arguments (no shell), captures exit code, stdout and stderr.
#include <filesystem>
#include <string>
#include <vector>

namespace haven::testing {

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

RunResult run_haven(const std::vector<std::string>& args, const std::string& stdin_text = {});

// Absolute path of a file in the source tree, e.g. source_path("examples/s1000/model.fml.yaml").
std::string source_path(const std::string& relative);

// A fresh empty folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  // Writes a file in the folder and returns its path.
  std::string write(const std::string& name, const std::string& content) const;

 private:
  std::filesystem::path path_;
};

}  // namespace haven::testing
