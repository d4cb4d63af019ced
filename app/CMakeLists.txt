# binpick::app — the closed loop, Monte-Carlo runner, gate, reports; and the `binpick` CLI.
file(GLOB BINPICK_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER BINPICK_APP_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
if(BINPICK_CORE_ONLY)
  # Without the simulator only the real-sensor commands exist (validate, model, recognize).
  list(FILTER BINPICK_APP_SOURCES EXCLUDE REGEX ".*/sim_.*\\.cpp$")
endif()
add_library(binpick_app ${BINPICK_APP_SOURCES})
add_library(binpick::app ALIAS binpick_app)
target_include_directories(binpick_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(binpick_app PUBLIC binpick::core binpick::recognition binpick::planning
                      PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
if(NOT BINPICK_CORE_ONLY)
  target_link_libraries(binpick_app PUBLIC binpick::sim binpick::render)
  target_compile_definitions(binpick_app PUBLIC BINPICK_WITH_SIM=1)
endif()

add_executable(binpick src/main.cpp)
target_link_libraries(binpick PRIVATE binpick::app CLI11::CLI11 nlohmann_json::nlohmann_json)
