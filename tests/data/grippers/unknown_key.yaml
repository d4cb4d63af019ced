max_opening: 0.12
finger_lenght: 0.05
