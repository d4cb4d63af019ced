# The project's own object models. The committed files in block/ and casting/ are the output of
# binpick_generate_models (core/src/model_generate.cpp); regenerate them with the target below.
add_executable(binpick_generate_models generate_models.cpp)
target_link_libraries(binpick_generate_models PRIVATE binpick::core)

add_custom_target(binpick_regenerate_models
  COMMAND binpick_generate_models ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS binpick_generate_models
  COMMENT "Regenerating models/block and models/casting")
