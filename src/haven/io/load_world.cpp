// world::load_world (declared in haven/world/load.hpp): databases and source files → one World.
#include <fmt/format.h>

#include "haven/core/file.hpp"
#include "haven/io/world_formats.hpp"
#include "haven/world/load.hpp"

namespace haven::world {

core::Result<World> load_world(const std::vector<std::filesystem::path>& sources) {
  WorldData all;
  core::Diagnostics problems;
  std::optional<core::Error> first;
  if (sources.empty()) return core::fail(core::ErrorKind::usage, "no world source given");
  for (const auto& path : sources) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      problems.error({path.string(), 0, 0}, "no such file");
      if (!first)
        first = core::Error{
            core::ErrorKind::unreadable, fmt::format("{}: no such file", path.string()), {}};
      continue;
    }
    core::Result<WorldData> data = io::read_world_source(path);
    if (!data) {
      if (!first) first = data.error();
      if (data.error().details.empty())
        problems.error({path.string(), 0, 0}, data.error().message);
      else
        problems.append(data.error().details);
      continue;
    }
    merge(all, std::move(*data));
  }
  if (first) {
    core::Error e = *first;
    if (sources.size() > 1)
      e.message = fmt::format("cannot read the world ({} problems)", problems.error_count());
    e.details = std::move(problems);
    return std::unexpected(std::move(e));
  }
  return World::build(std::move(all));
}

}  // namespace haven::world
