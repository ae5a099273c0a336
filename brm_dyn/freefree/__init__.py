"""Free-free eigenvalues over α (Eq 24–25): the batched solver, the thesis and FE cases, the coupling against Figure 14, mode tracking by MAC, a root expanded onto the meshes."""
