haven_add_module(diagnosis DEPENDS fml core LIBS fmt::fmt nlohmann_json::nlohmann_json)
