"""The world: the paper's grid (:mod:`.grid`: map files, numbering, paths), the arrays the
learners run on (:mod:`.transitions`), maps drawn from the text (:mod:`.mapgen`, :mod:`.features`),
the grid as a Gymnasium environment (:mod:`.gym_env`) and worlds read from other environments
(:mod:`.external`). Nothing is imported here, so that loading one part does not load the others
(:mod:`.transitions` loads numba)."""
