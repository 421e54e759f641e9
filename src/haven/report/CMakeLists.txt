haven_add_module(report DEPENDS core fml world planning LIBS fmt::fmt)
