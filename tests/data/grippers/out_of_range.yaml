max_opening: -0.1
