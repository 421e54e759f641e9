haven_add_module(world DEPENDS core LIBS Boost::headers SQLite::SQLite3 fmt::fmt)
# Boost 1.74's MPL casts -1 into small enums, which clang ≥ 16 rejects in constant expressions
# unless told otherwise (the fuzz preset builds with clang 19). PUBLIC: world.hpp includes Boost.
target_compile_options(haven_world PUBLIC
  $<$<CXX_COMPILER_ID:Clang>:-Wno-enum-constexpr-conversion>)
