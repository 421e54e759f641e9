#pragma once
// One entry point for `--world` (planner, simulator, validator): a list of sources, each either
// an on-board database (`.sqlite`, `.db`) or a source file in one of the formats of formats.md
// (QGC `.plan`, WPL 110, GeoJSON, ASTM F3548 JSON, SRTM `.hgt`; kind by content). The sources
// are merged in order and the world is built once; every problem of every source is reported,
// located, in one error.
//
// Declared here for the world's users; defined in the io module (which knows the file formats),
// so a program calling it links `haven::io` (the haven executable links every module).
#include <filesystem>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/world/world.hpp"

namespace haven::world {

core::Result<World> load_world(const std::vector<std::filesystem::path>& sources);

}  // namespace haven::world
