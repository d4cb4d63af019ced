# binpick::recognition — range image -> features -> pair votes -> Hough peaks -> detected + possible.
# Depends on core (Eigen) only.
binpick_module(recognition)
target_link_libraries(binpick_recognition PUBLIC binpick::core)
