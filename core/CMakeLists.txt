# binpick::core — value types shared by all modules and their file I/O.
binpick_module(core)
target_link_libraries(binpick_core
  PUBLIC Eigen3::Eigen spdlog::spdlog
  PRIVATE assimp::assimp PNG::PNG yaml-cpp nlohmann_json::nlohmann_json)
# Eigen's and spdlog's headers are third-party: keep their warnings out of ours.
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(binpick_core SYSTEM PUBLIC ${_eigen_inc})
target_compile_definitions(binpick_core PUBLIC BINPICK_VERSION="${PROJECT_VERSION}")
# The checkout's absolute path lives in a generated header, not on the command line (ccache).
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/source_paths.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/binpick/core/source_paths.hpp @ONLY)
target_include_directories(binpick_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
