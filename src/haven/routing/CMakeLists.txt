haven_add_module(routing DEPENDS core LIBS Boost::headers fmt::fmt)
