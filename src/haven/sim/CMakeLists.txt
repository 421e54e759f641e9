haven_add_module(sim DEPENDS core prognostics)
