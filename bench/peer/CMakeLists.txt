# The peer of issue 9: OpenCV's surface_matching PPF detector, benchmark-only. Built only when
# OpenCV with surface_matching is installed (Debian: libopencv-contrib-dev; scripts/bench installs it).
find_package(OpenCV QUIET COMPONENTS core surface_matching)
if(OpenCV_FOUND)
  set(_peer_includes ${OpenCV_INCLUDE_DIRS})
  set(_peer_libs ${OpenCV_LIBS})
else()
  # libopencv-contrib-dev alone ships no OpenCVConfig.cmake (that is in libopencv-dev): look for
  # the two libraries and the header directly.
  find_path(BINPICK_OPENCV_INCLUDE_DIR opencv2/surface_matching.hpp PATH_SUFFIXES opencv4)
  find_library(BINPICK_OPENCV_CORE_LIBRARY opencv_core)
  find_library(BINPICK_OPENCV_SM_LIBRARY opencv_surface_matching)
  if(NOT BINPICK_OPENCV_INCLUDE_DIR OR NOT BINPICK_OPENCV_CORE_LIBRARY OR NOT BINPICK_OPENCV_SM_LIBRARY)
    message(STATUS "binpick: OpenCV surface_matching not found; binpick_ppf_peer not built")
    return()
  endif()
  set(_peer_includes ${BINPICK_OPENCV_INCLUDE_DIR})
  set(_peer_libs ${BINPICK_OPENCV_SM_LIBRARY} ${BINPICK_OPENCV_CORE_LIBRARY})
endif()
add_executable(binpick_ppf_peer ppf_peer.cpp)
target_include_directories(binpick_ppf_peer SYSTEM PRIVATE ${_peer_includes})
target_link_libraries(binpick_ppf_peer PRIVATE binpick::recognition binpick::core ${_peer_libs}
                      nlohmann_json::nlohmann_json spdlog::spdlog)
