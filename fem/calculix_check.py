"""Cross-check of a cantilever solution against CalculiX (``ccx``) on the same mesh.

The deck (modal_data.formats.calculix) has the same hex20 mesh (C3D20, full integration), material and
attachment (DOF 1–3 of every region node fixed: an RBE2 interface with A clamped), n_modes + 2
modes in one ``*FREQUENCY`` step. Compared, per degenerate group (pair sums of squares per direction,
independent of how a pair is oriented and of mode signs):

- frequencies;
- CalculiX's participation factors Φ_Eᵀ M r over the free DOF only, r the rigid motions about
  the global origin, against ours computed the same way (Φ_Eᵀ M_II G_I);
- how that factor differs from our Eq 13 coupling M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA: by the
  interface term Φ_Eᵀ M_IA (the consistent-mass coupling between interior DOF and the
  attachment region), and by the attachment region's own mass, which CalculiX leaves out.
"""

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from fem.errors import CalculiXError
from fem.modes import CantileverModes
from fem.model import rigid_body_field
from modal_data import DOF_NAMES, degenerate_groups
from modal_data.formats.calculix import export_calculix, read_calculix_dat


def ccx_available() -> bool:
    return shutil.which("ccx") is not None


def pair_invariants(groups, factors) -> np.ndarray:
    """(n_groups, 6): √(Σ over the group of factor²) per direction."""
    return np.sqrt(np.array([(factors[g] ** 2).sum(axis=0) for g in groups]))


def run_ccx(modal_set, workdir: Path, n_modes: int, timeout: float = 600.0):
    """Write the deck, run ccx (one thread, for repeatable timing; at most ``timeout`` s) and
    read its .dat. Raises :class:`fem.errors.CalculiXError` when ccx fails or times out."""
    export_calculix(workdir / "tube.inp", modal_set, n_modes)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "CCX_NPROC_EQUATION_SOLVER": "1"}
    try:
        run = subprocess.run(["ccx", "-i", "tube"], cwd=workdir, env=env, capture_output=True, text=True,
                             timeout=timeout)
    except subprocess.TimeoutExpired:
        raise CalculiXError(f"ccx ran longer than {timeout:g} s in {workdir}") from None
    if run.returncode != 0 or "ERROR" in run.stdout:
        raise CalculiXError(f"ccx failed in {workdir}:\n{run.stdout[-2000:]}")
    return read_calculix_dat(workdir / "tube.dat")


def calculix_cross_check(res: CantileverModes, modal_set) -> pd.DataFrame:
    """One row per degenerate group: our and CalculiX's frequency (Hz) and the per-direction
    invariants of CalculiX's factors, of ours computed CalculiX's way, of M_AE (about A) and of
    the interface term. ``attrs`` carry the largest relative differences and the region mass."""
    p = res.part
    phi = res.phi_E
    g_int = rigid_body_field(res.model.mesh.points, res.model.dofs_per_node, (0.0, 0.0, 0.0))[p.interior]
    ccx_way = phi.T @ (p.M_II @ g_int)
    interface = phi.T @ p.M_IA
    with tempfile.TemporaryDirectory() as d:
        theirs = run_ccx(modal_set, Path(d), res.n_modes + 2)
    # CalculiX solves two extra modes so that a degenerate pair cut by n_modes is recognised
    # and left out (a half pair has no orientation-free invariant)
    groups = [g for g in degenerate_groups(theirs.frequencies_hz) if g[-1] < res.n_modes]
    inv = {"ccx": pair_invariants(groups, theirs.participation), "ours_ccx_way": pair_invariants(groups, ccx_way),
           "M_AE": pair_invariants(groups, res.M_AE), "interface": pair_invariants(groups, interface)}
    rows = []
    for i, g in enumerate(groups):
        row = {"modes": "+".join(str(k + 1) for k in g), "type": res.mode_types[g[0]],
               "ours_hz": res.frequencies_hz[g[0]], "ccx_hz": theirs.frequencies_hz[g[0]],
               "freq_rel_diff": res.frequencies_hz[g[0]] / theirs.frequencies_hz[g[0]] - 1}
        for key, v in inv.items():
            row.update({f"{key}_{d}": v[i, j] for j, d in enumerate(DOF_NAMES)})
        rows.append(row)
    df = pd.DataFrame(rows)
    coupled = inv["ccx"] > 1e-6 * inv["ccx"].max()  # entries that are not round-off
    df.attrs.update({
        "max_freq_rel_diff": float(np.abs(df["freq_rel_diff"]).max()),
        "max_participation_rel_diff": float(np.max(np.abs(inv["ours_ccx_way"] - inv["ccx"])[coupled]
                                                   / inv["ccx"][coupled])),
        "interface_over_M_AE_max": float(np.max(inv["interface"][coupled] / inv["M_AE"][coupled])),
        "region_mass_fraction": float(p.M_AA[0, 0] / res.M_AR[0, 0]),
        "n_dof": res.model.n_dof,
    })
    return df
