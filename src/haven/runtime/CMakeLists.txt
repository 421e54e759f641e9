haven_add_module(runtime DEPENDS core fml planning)
