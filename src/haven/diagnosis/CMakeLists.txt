haven_add_module(diagnosis DEPENDS fml core LIBS fmt::fmt)
