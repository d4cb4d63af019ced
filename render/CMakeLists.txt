# binpick::render — OSMesa depth/label rendering and the range-finder sensor model.
binpick_module(render)
target_link_libraries(binpick_render PUBLIC binpick::core PRIVATE PkgConfig::OSMESA)
