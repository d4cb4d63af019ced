find_package(GTest REQUIRED)
include(GoogleTest)

set(BINPICK_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/test_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/test_paths.hpp @ONLY)

# Test files are compiled in batches of four: one translation unit per batch includes them, so
# GoogleTest's, Eigen's and the modules' headers are parsed once per batch rather than once per
# file. File-local helpers therefore have names distinct across the files of a suite. The batch
# files include the test files by paths relative to themselves (CMake's UNITY_BUILD writes
# absolute ones), so checkouts in different folders share ccache entries.
set(BINPICK_TEST_BATCH_SIZE 4)
function(binpick_test_batches module out_var)
  set(_dir ${CMAKE_CURRENT_BINARY_DIR}/batches)
  set(_batches)
  set(_text "")
  set(_count 0)
  list(LENGTH ARGN _left)
  foreach(_src IN LISTS ARGN)
    file(RELATIVE_PATH _rel ${_dir} ${_src})
    string(APPEND _text "#include \"${_rel}\"\n")
    math(EXPR _count "${_count} + 1")
    math(EXPR _left "${_left} - 1")
    if(_count EQUAL BINPICK_TEST_BATCH_SIZE OR _left EQUAL 0)
      list(LENGTH _batches _index)
      set(_file ${_dir}/${module}_${_index}.cpp)
      file(CONFIGURE OUTPUT ${_file} CONTENT "${_text}" @ONLY)  # rewritten only when it changes
      list(APPEND _batches ${_file})
      set(_text "")
      set(_count 0)
    endif()
  endforeach()
  set(${out_var} ${_batches} PARENT_SCOPE)
endfunction()

# One test program per module folder: tests/<module>/*.cpp (the files mirror the module's sources).
function(binpick_add_test_suite module)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _srcs)
    return()
  endif()
  list(SORT _srcs)
  binpick_test_batches(${module} _batches ${_srcs})
  # The test files are listed too (not compiled on their own) so that editors and IDEs see them.
  set_source_files_properties(${_srcs} PROPERTIES HEADER_FILE_ONLY ON)
  add_executable(binpick_${module}_tests ${_batches} ${_srcs})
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
