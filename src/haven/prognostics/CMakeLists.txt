haven_add_module(prognostics DEPENDS core LIBS yaml-cpp fmt::fmt)
