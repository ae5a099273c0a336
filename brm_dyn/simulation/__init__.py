"""The nonlinear simulation (Eq 1–10, 22–23): scenario, state layout, quaternions, the right-hand side and its compiled kernel (the only numba importer), ``engagement.simulate``."""
