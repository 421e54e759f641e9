# Every <name>_fuzz.cpp here is one libFuzzer target `fuzz_<name>`; its seeds are in
# corpus/<name>/ and the crash inputs found and fixed are kept in crashes/<name>/.
# Each file declares the haven modules it needs in a first-line comment:
#   // fuzz-depends: fml core
add_custom_target(fuzz_all)
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(src IN LISTS fuzz_sources)
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name ${stem})
  file(STRINGS ${src} first_line LIMIT_COUNT 1)
  string(REGEX REPLACE "^// fuzz-depends:[ ]*" "" deps "${first_line}")
  separate_arguments(deps)
  add_executable(fuzz_${name} ${src})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  foreach(dep IN LISTS deps)
    target_link_libraries(fuzz_${name} PRIVATE haven_${dep})
  endforeach()
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  haven_warnings(fuzz_${name})
  add_dependencies(fuzz_all fuzz_${name})
endforeach()
