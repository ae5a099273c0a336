"""Refinement and formulation study of the 9-node Reissner–Mindlin shell (fem.element.mindlin_shell).

Base-clamped transmitter (thesis Figure 11), first 10 cantilever modes (Hz). Prints:
1. the mesh ladder (n_theta × n_z) with the largest change of the first 6 distinct frequencies
   from the previous rung — the evidence behind fem.mesh.shell.LEVELS;
2. MITC9 assumed strain against the plain displacement-based element (membrane locking);
3. the through-thickness rule (2, 3, 4 Gauss points);
4. the drilling factor α (k_d = α κ G t);
5. the rigid-mass error |GᵀMG − exact| / exact under refinement.

Run: python bench/shell_study.py   (about 20 s on 2 cores)
"""

import time

import numpy as np

from fem.body import transmitter
from fem.element import mindlin_shell
from fem.mesh.shell import make_mesh
from fem.model import FEModel, assemble_model, rigid_body_field
from fem.modes import cantilever_modes
from modal_data import distinct_frequencies

BODY = transmitter()
LADDER = [(8, 4), (12, 6), (16, 8), (24, 12), (32, 16), (48, 24)]


def shell_model(n_theta, n_z, **element_options) -> FEModel:
    return assemble_model(BODY, make_mesh(BODY, n_theta, n_z), "shell", **element_options)


def frequencies(n_theta, n_z, **element_options) -> np.ndarray:
    return cantilever_modes(shell_model(n_theta, n_z, **element_options), n_modes=10).frequencies_hz


def row(label, f):
    print(f"{label:>22s} " + " ".join(f"{v:8.4f}" for v in f))


def main():
    print("1. mesh ladder, MITC9, 3 thickness points, alpha = %.0e (Hz)" % mindlin_shell.DRILLING_FACTOR)
    prev = None
    for nt, nz in LADDER:
        t0 = time.perf_counter()
        f = frequencies(nt, nz)
        dt = time.perf_counter() - t0
        change = "" if prev is None else f"  max change of 6 distinct: {100 * np.max(np.abs(distinct_frequencies(f, 6) / distinct_frequencies(prev, 6) - 1)):.3f} %"
        row(f"{nt}x{nz} ({dt:.1f} s)", f)
        if change:
            print(" " * 23 + change)
        prev = f
    print("\n2. membrane/shear locking: displacement-based (full 3x3) vs MITC9")
    for nt, nz in LADDER[:5]:
        row(f"displ {nt}x{nz}", frequencies(nt, nz, assumed_strain=False))
        row(f"MITC9 {nt}x{nz}", frequencies(nt, nz))
    print("\n3. through-thickness Gauss points, 16x8")
    ref = frequencies(16, 8, n_thickness=6)
    for nth in (2, 3, 4):
        f = frequencies(16, 8, n_thickness=nth)
        row(f"{nth} points", f)
        print(" " * 23 + f"max rel. diff. vs 6 points: {np.max(np.abs(f / ref - 1)):.1e}")
    print("\n4. drilling factor alpha, 16x8")
    ref = frequencies(16, 8, drilling_factor=1e-4)
    for alpha in (1e-4, 1e-3, 1e-2, 1e-1, 1.0):
        f = frequencies(16, 8, drilling_factor=alpha)
        row(f"alpha {alpha:.0e}", f)
        print(" " * 23 + f"max rel. diff. vs 1e-4: {np.max(np.abs(f / ref - 1)):.1e}")
    print("\n5. rigid mass about the origin: |GᵀMG − exact| / |exact| (volume; max per column tx..rz)")
    exact = BODY.rigid_mass_about((0.0, 0.0, 0.0))
    for nt in (4, 8, 16, 32):
        m = shell_model(nt, 1)
        g = rigid_body_field(m.mesh.points, 6, (0.0, 0.0, 0.0))
        rigid = g.T @ (m.M @ g)
        err = np.abs(rigid - exact).max(axis=0) / np.abs(exact).max(axis=0)
        print(f"{nt:>4d}x1  volume {rigid[0, 0] / exact[0, 0] - 1:+.2e}  " + " ".join(f"{e:.2e}" for e in err))

if __name__ == "__main__":
    main()
