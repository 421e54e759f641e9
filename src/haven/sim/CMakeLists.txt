haven_add_module(sim DEPENDS core prognostics LIBS yaml-cpp fmt::fmt)
