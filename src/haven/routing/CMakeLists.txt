haven_add_module(routing DEPENDS core world LIBS Boost::headers fmt::fmt)

# OMPL for bench/routing_bench.cpp only (TOOLCHAIN.md: its CMake config is broken on Debian, so
# link libompl directly). A bench names it `omplbench` on its `bench-depends:` line.
if(HAVEN_BENCH AND NOT TARGET haven_omplbench)
  add_library(haven_omplbench INTERFACE)
  target_include_directories(haven_omplbench SYSTEM INTERFACE /usr/include/ompl-1.5 /usr/include/eigen3)
  target_link_libraries(haven_omplbench INTERFACE ompl)
endif()
