# The `haven` executable. Every *.cpp here is linked in; each subcommand file registers itself
# with the command registry (command.hpp), so adding a subcommand touches no other file.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER app_sources EXCLUDE REGEX "_test\\.cpp$")
add_executable(haven ${app_sources})
target_compile_definitions(haven PRIVATE HAVEN_VERSION="${PROJECT_VERSION}")
target_include_directories(haven PRIVATE ${PROJECT_SOURCE_DIR})
# Link every module library that exists (the CLI is the one place that uses them all).
foreach(dir IN LISTS haven_module_dirs)
  get_filename_component(mod ${dir} NAME)
  if(TARGET haven_${mod})
    target_link_libraries(haven PRIVATE haven_${mod})
  endif()
endforeach()
target_link_libraries(haven PRIVATE CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
haven_warnings(haven)

# CLI behaviour tests (exit codes, messages): tests/cli/, run against this binary.
