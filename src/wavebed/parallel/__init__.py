"""One run over several MPI ranks: the box cut into sub-boxes, the grains of each and their ghosts."""
