# haven_add_module(NAME [DEPENDS mod…] [LIBS target…])
#
# One module = one folder = one static library `haven_<NAME>` (alias haven::<NAME>).
# Sources: every *.cpp of the folder and of detail/, except *_test.cpp.
# Tests:   every *_test.cpp of the folder becomes one GoogleTest executable
#          `haven_<NAME>_test`, registered with CTest as `<NAME>`.
# Includes are rooted at src/: #include "haven/<NAME>/file.hpp".

function(haven_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  # g++ 12 at -O2/-O3 raises -Wrestrict on libstdc++'s own std::string concatenation
  # (GCC bugs 105329 / 105651, fixed in g++ 13): a false positive in the library's code, not
  # ours, so the release build could not use -Werror at all. Only that warning, only g++ < 13.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
    # At -O3, g++ 12 also raises -Wmaybe-uninitialized inside Boost.Geometry's rescale policy and
    # libstdc++'s optional once they are inlined into our code. In the optimised build it stays
    # a warning (printed, not fatal); the dev build (ASan + UBSan, the CI gate) keeps it an error.
    if(CMAKE_BUILD_TYPE STREQUAL "Release")
      target_compile_options(${target} PRIVATE -Wno-error=maybe-uninitialized)
    endif()
  endif()
  if(HAVEN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(haven_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPENDS;LIBS;TEST_LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/detail/*.cpp)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/detail/*_test.cpp)
  if(tests)
    list(REMOVE_ITEM sources ${tests})
  endif()
  set(lib haven_${name})
  if(sources)
    add_library(${lib} STATIC ${sources})
    set(scope PUBLIC)
  else()
    add_library(${lib} INTERFACE)
    set(scope INTERFACE)
  endif()
  add_library(haven::${name} ALIAS ${lib})
  target_include_directories(${lib} ${scope} ${PROJECT_SOURCE_DIR}/src)
  foreach(dep IN LISTS ARG_DEPENDS)
    target_link_libraries(${lib} ${scope} haven_${dep})
  endforeach()
  if(ARG_LIBS)
    target_link_libraries(${lib} ${scope} ${ARG_LIBS})
  endif()
  if(sources)
    haven_warnings(${lib})
  endif()

  if(tests AND NOT HAVEN_FUZZ)
    add_executable(${lib}_test ${tests})
    target_link_libraries(${lib}_test PRIVATE ${lib} GTest::gtest_main GTest::gmock
                          rapidcheck rapidcheck_gtest ${ARG_TEST_LIBS})
    target_compile_definitions(${lib}_test PRIVATE
      HAVEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_target_properties(${lib}_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    haven_warnings(${lib}_test)
    add_test(NAME ${name} COMMAND ${lib}_test)
    # RapidCheck: fixed seed so that a run is repeatable; `RC_PARAMS` overrides it.
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "RC_PARAMS=seed=20261213 max_success=200")
  endif()
endfunction()
