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
                      nlohmann_json::nlohmann_json PRIVATE Threads::Threads yaml-cpp)
if(NOT BINPICK_CORE_ONLY)
  target_link_libraries(binpick_app PUBLIC binpick::sim binpick::render)
  target_compile_definitions(binpick_app PUBLIC BINPICK_WITH_SIM=1)
endif()

add_executable(binpick src/main.cpp)
target_link_libraries(binpick PRIVATE binpick::app CLI11::CLI11 nlohmann_json::nlohmann_json)

# The default scene is embedded in the binary so `binpick run` works with no arguments.
file(READ ${PROJECT_SOURCE_DIR}/scenes/default.yaml BINPICK_DEFAULT_SCENE_YAML)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/default_scene.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/binpick/app/default_scene.hpp @ONLY)
target_include_directories(binpick_app PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/default.yaml)
