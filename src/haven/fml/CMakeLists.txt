haven_add_module(fml DEPENDS core LIBS yaml-cpp nlohmann_json::nlohmann_json fmt::fmt)
