haven_add_module(world DEPENDS core LIBS Boost::headers SQLite::SQLite3 fmt::fmt)
