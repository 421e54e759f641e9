#include "haven/core/file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

namespace haven::core {

Result<std::string> read_text_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return fail(ErrorKind::unreadable,
                fmt::format("{}: is a directory, expected a file", path.string()));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return fail(ErrorKind::unreadable,
                fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return fail(ErrorKind::unreadable, fmt::format("{}: read error", path.string()));
  return buffer.str();
}

Result<void> write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  // fmt rather than string concatenation: g++ 12 -O2 raises a false -Wrestrict on the latter.
  std::string tmpl = (dir / fmt::format(".{}.tmpXXXXXX", path.filename().string())).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    return fail(ErrorKind::unreadable, fmt::format("{}: cannot create a temporary file: {}",
                                                   path.string(), std::strerror(errno)));
  }
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmpl.c_str());
      return fail(ErrorKind::unreadable, fmt::format("{}: write failed: {}", path.string(), why));
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmpl.c_str());
    return fail(ErrorKind::unreadable,
                fmt::format("{}: flush failed: {}", path.string(), std::strerror(errno)));
  }
  // mkstemp creates 0600; outputs are ordinary files.
  ::chmod(tmpl.c_str(), 0644);
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmpl.c_str());
    return fail(ErrorKind::unreadable, fmt::format("{}: cannot write: {}", path.string(), why));
  }
  return {};
}

}  // namespace haven::core
