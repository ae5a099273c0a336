"""Base clamp vs a clamped side patch: why NASTRAN's first bending pair is split (Figure 12).

An axisymmetric base clamp gives a degenerate bending pair. Figure 12's 8.59 / 10.31 / 16.73 Hz
are lower and split, as a clamp on one side of the wall gives: the patch is stiffer for bending
in one plane than in the other. A small grid search over the patch's axial length and angular
width (centred at mid-length, azimuth 0) finds the patch whose first three frequencies come
closest to given targets (RMS of the relative differences). It uses the coarse hex20 solid,
whose outer-wall nodes are the physical wall: a search, not a converged result.
"""

import numpy as np
import pandas as pd

from fem.attachment import BaseRegion, SidePatch
from fem.body import HollowCylinder
from fem.model import build_model
from fem.modes import cantilever_modes

Z_LENGTHS_M = (0.5, 1.0, 2.0, 4.0)
ANGULAR_WIDTHS_DEG = (45.0, 90.0, 135.0, 180.0)
SEARCH_MODEL, SEARCH_LEVEL = "solid", "coarse"


def side_patch_search(body: HollowCylinder, target_hz, progress=lambda items, desc: items) -> pd.DataFrame:
    """One row per attachment (the base clamp first, then each patch of the grid) with its
    first three frequencies (Hz), mode types and the RMS relative difference to ``target_hz``;
    the column ``closest`` marks the best patch."""
    model = build_model(body, SEARCH_MODEL, SEARCH_LEVEL)
    target = np.asarray(target_hz, dtype=float)
    regions = [BaseRegion()] + [SidePatch(z_centre=0.5 * body.length, z_length=zl, angular_width_deg=w)
                                for zl in Z_LENGTHS_M for w in ANGULAR_WIDTHS_DEG]
    rows = []
    for region in progress(regions, "attachment study"):
        res = cantilever_modes(model, region, n_modes=3)
        f = res.frequencies_hz
        d = region.describe()
        rows.append({"attachment": d["kind"], "z_centre_m": d.get("z_centre"), "z_length_m": d.get("z_length"),
                     "angular_width_deg": d.get("angular_width_deg"), "azimuth_deg": d.get("azimuth_deg"),
                     "n_region_nodes": res.part.region_nodes.size,
                     **{f"f{k + 1}_hz": f[k] for k in range(3)},
                     **{f"type{k + 1}": res.mode_types[k] for k in range(3)},
                     **{f"target{k + 1}_hz": target[k] for k in range(3)},
                     "rms_rel_diff": float(np.sqrt(np.mean((f / target - 1.0) ** 2)))})
    df = pd.DataFrame(rows)
    side = df["attachment"] == "side"
    df["closest"] = False
    df.loc[df.loc[side, "rms_rel_diff"].idxmin(), "closest"] = True
    df.attrs["model"] = f"{body.name} {SEARCH_MODEL} ({SEARCH_LEVEL} mesh)"
    return df
