# binpick::sim — Bullet world: bin, drop, settle, pick execution, ground truth.
binpick_module(sim)
target_link_libraries(binpick_sim PUBLIC binpick::core PRIVATE binpick::third_party::bullet)
