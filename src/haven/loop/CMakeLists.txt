haven_add_module(loop DEPENDS core fml monitor diagnosis prognostics world io planning validation runtime sim
                 LIBS fmt::fmt nlohmann_json::nlohmann_json)
