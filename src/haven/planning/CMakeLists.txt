haven_add_module(planning DEPENDS core fml LIBS fmt::fmt nlohmann_json::nlohmann_json)
