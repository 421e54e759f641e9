haven_add_module(report DEPENDS core LIBS fmt::fmt)
