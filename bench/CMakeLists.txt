# One benchmark program per stage folder: bench/<module>/*.cpp.
function(binpick_add_bench module)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(binpick_bench_${module} ${_srcs})
  target_link_libraries(binpick_bench_${module} PRIVATE ${ARGN} benchmark::benchmark)
endfunction()

binpick_add_bench(core binpick::core)
binpick_add_bench(recognition binpick::recognition binpick::core)
binpick_add_bench(planning binpick::planning binpick::core)
if(NOT BINPICK_CORE_ONLY)
  binpick_add_bench(sim binpick::sim binpick::core)
  binpick_add_bench(render binpick::render binpick::sim binpick::core)
  binpick_add_bench(app binpick::app)
endif()
# Developers' tools over rendered frames (ground truth read for the report only).
add_executable(binpick_trace_frame tools/trace_frame.cpp)
target_link_libraries(binpick_trace_frame PRIVATE binpick::recognition binpick::core nlohmann_json::nlohmann_json)
# OpenCV's PPF detector as the recognition peer; skipped when OpenCV is absent.
add_subdirectory(peer)
