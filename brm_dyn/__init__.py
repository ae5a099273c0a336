"""The two-body BRM spacecraft: inertia, Eq 14–18 transforms, free-free eigenvalues (Eq 24–25)."""
