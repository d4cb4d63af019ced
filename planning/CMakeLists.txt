# binpick::planning — environment boxes, ranking, straight-line approach, FCL checks, URDF arm.
binpick_module(planning)
# tinyxml is the XML parser urdfdom itself is built on; the URDF pre-check reads it directly.
find_library(BINPICK_TINYXML_LIBRARY NAMES tinyxml REQUIRED)
target_link_libraries(binpick_planning PUBLIC binpick::core
  PRIVATE fcl PkgConfig::URDFDOM assimp::assimp ${BINPICK_TINYXML_LIBRARY})
