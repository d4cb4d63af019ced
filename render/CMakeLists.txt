# binpick::render — OpenGL (OSMesa or EGL) depth/label rendering and the range-finder sensor model.
binpick_module(render)
# GL itself is called through the back ends' GetProcAddress (gl_api.hpp): no libGL/libOpenGL is linked.
target_link_libraries(binpick_render PUBLIC binpick::core PRIVATE PkgConfig::EGL)
# Random123 (Philox, the sensor noise streams) is header-only: Debian's librandom123-dev.
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h)
if(NOT RANDOM123_INCLUDE_DIR)
  message(FATAL_ERROR "Random123/philox.h not found: install librandom123-dev (scripts/setup does)")
endif()
target_include_directories(binpick_render SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR})
if(OSMESA_FOUND)
  target_link_libraries(binpick_render PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(binpick_render PRIVATE BINPICK_HAVE_OSMESA=1)
endif()
