haven_add_module(runtime DEPENDS core fml monitor diagnosis prognostics world routing planning validation)
