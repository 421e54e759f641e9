# Every *_test.cpp here tests the `haven` executable from the outside: arguments in, exit code,
# stdout, stderr and files out. One GoogleTest program, registered with CTest as `cli`.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(haven_cli_test ${cli_tests} run_haven.cpp)
target_link_libraries(haven_cli_test PRIVATE GTest::gtest_main GTest::gmock haven_core
                      nlohmann_json::nlohmann_json)
target_include_directories(haven_cli_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(haven_cli_test PRIVATE HAVEN_BINARY="$<TARGET_FILE:haven>"
                           HAVEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(haven_cli_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(haven_cli_test haven)
haven_warnings(haven_cli_test)
add_test(NAME cli COMMAND haven_cli_test)
