haven_add_module(io DEPENDS core world LIBS nlohmann_json::nlohmann_json fmt::fmt)
