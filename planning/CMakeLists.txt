# binpick::planning — environment boxes, ranking, straight-line approach, FCL checks, URDF arm.
binpick_module(planning)
target_link_libraries(binpick_planning PUBLIC binpick::core PRIVATE fcl PkgConfig::URDFDOM assimp::assimp)
