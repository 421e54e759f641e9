# What crosses modules: CLI behaviour tests (cli/), scenarios, oracles. Fuzz targets are built
# by the separate `fuzz` preset (tests/fuzz/).
add_subdirectory(cli)
