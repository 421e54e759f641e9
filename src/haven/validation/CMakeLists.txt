haven_add_module(validation DEPENDS core fml prognostics world planning LIBS fmt::fmt Boost::headers)
