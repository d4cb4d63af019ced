# binpick_module(<name>): the library target binpick_<name> (alias binpick::<name>) from
# <name>/src/*.cpp with public headers in <name>/include. A module whose sources are not
# written yet still configures (an empty translation unit), so the tree builds at every step.
function(binpick_module name)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  if(ARGN)
    list(FILTER _srcs EXCLUDE REGEX "${ARGN}")
  endif()
  if(NOT _srcs)
    set(_empty ${CMAKE_CURRENT_BINARY_DIR}/binpick_${name}_empty.cpp)
    file(WRITE ${_empty} "// module ${name} has no sources yet\n")
    set(_srcs ${_empty})
  endif()
  add_library(binpick_${name} ${_srcs})
  add_library(binpick::${name} ALIAS binpick_${name})
  target_include_directories(binpick_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
endfunction()
