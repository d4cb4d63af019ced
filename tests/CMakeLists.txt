find_package(GTest REQUIRED)
include(GoogleTest)

set(BINPICK_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/test_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/test_paths.hpp @ONLY)

# One test program per module folder: tests/<module>/*.cpp (the files mirror the module's sources).
function(binpick_add_test_suite module)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(binpick_${module}_tests ${_srcs})
  target_link_libraries(binpick_${module}_tests PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
  # test_paths.hpp: BINPICK_SHARED_ASSETS, BINPICK_TEST_DATA, BINPICK_SOURCE_DIR.
  # tests/ itself: helpers every module's tests share (expect_throws.hpp).
  target_include_directories(binpick_${module}_tests PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(binpick_${module}_tests
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${module})
endfunction()

binpick_add_test_suite(core binpick::core yaml-cpp nlohmann_json::nlohmann_json)
binpick_add_test_suite(recognition binpick::recognition binpick::core)
binpick_add_test_suite(planning binpick::planning binpick::core)
if(NOT BINPICK_CORE_ONLY)
  binpick_add_test_suite(sim binpick::sim binpick::core)
  binpick_add_test_suite(render binpick::render binpick::core)
  binpick_add_test_suite(app binpick::app binpick::core nlohmann_json::nlohmann_json)
endif()
