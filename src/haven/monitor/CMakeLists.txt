haven_add_module(monitor DEPENDS core fml LIBS fmt::fmt nlohmann_json::nlohmann_json)
