haven_add_module(planning DEPENDS core fml diagnosis prognostics world routing LIBS fmt::fmt nlohmann_json::nlohmann_json)
