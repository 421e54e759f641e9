haven_add_module(core LIBS fmt::fmt nlohmann_json::nlohmann_json ${GeographicLib_LIBRARIES})
target_include_directories(haven_core SYSTEM PUBLIC ${GeographicLib_INCLUDE_DIRS})
