# Not a real model: the scene loader only resolves paths. Model files are checked by load_model.
