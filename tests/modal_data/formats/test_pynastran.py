"""pyNastran reads our OP4 (ASCII, binary) and DMIG back. pyNastran 1.4.1 pins numpy < 2, so it
lives in its own virtual environment (``.ci/run`` makes ``.ci/venv-pynastran``) and runs in a
subprocess; the test is skipped unless ``BRM_PYNASTRAN_PYTHON`` names that environment's python."""

import json
import os
import subprocess

import numpy as np
import pytest

from modal_data.formats import export

PYTHON = os.environ.get("BRM_PYNASTRAN_PYTHON")
pytestmark = pytest.mark.skipif(not PYTHON, reason="BRM_PYNASTRAN_PYTHON (a python with pyNastran) not set")

SCRIPT = r"""
import json, sys, warnings
import numpy as np, scipy.io
warnings.simplefilter("ignore")
from pyNastran.op4.op4 import read_op4
from pyNastran.bdf.bdf import BDF
op4_ascii, op4_binary, dmig, mat = sys.argv[1:5]
ref = scipy.io.loadmat(mat)
out = {}
for label, path in (("ascii", op4_ascii), ("binary", op4_binary)):
    d = read_op4(path, debug=False)
    for k in ("MAA", "KAA", "BAA"):
        out[f"op4_{label}_{k}"] = float(np.abs(np.asarray(d[k].data) - ref[k]).max())
model = BDF(debug=None)
model.read_bdf(dmig, punch=True, xref=False)
order = [tuple(o) for o in ref["DOFTAB"].astype(int).tolist()]
for name, key in (("MAAX", "MAA"), ("KAAX", "KAA"), ("BAAX", "BAA")):
    M, rows, cols = model.dmig[name].get_matrix(is_sparse=False, apply_symmetry=True)
    r = {v: k for k, v in rows.items()}
    c = {v: k for k, v in cols.items()}
    A = np.asarray(M)[np.ix_([r[o] for o in order], [c[o] for o in order])]
    out[f"dmig_{key}"] = float(np.abs(A - ref[key]).max() / max(np.abs(ref[key]).max(), 1e-300))
out["grid_a"] = model.nodes[1].xyz.tolist()
out["spoints"] = sorted(int(s) for s in model.spoints)
print(json.dumps(out))
"""


def test_pynastran_reads_op4_and_dmig(tmp_path, fe_set):
    paths = {p.name.removeprefix(fe_set.name + "."): str(p)
             for fmt in ("op4", "dmig", "mat") for p in export(fe_set, fmt, tmp_path, damping_ratio=0.02)}
    r = subprocess.run([PYTHON, "-c", SCRIPT, paths["op4"], paths["binary.op4"], paths["dmig"], paths["mat"]],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    for k, v in got.items():
        if k.startswith("op4_"):
            assert v == 0.0, k  # 17 digits / binary doubles: exact
        elif k.startswith("dmig_"):
            assert v <= 1e-10, (k, v)
    np.testing.assert_array_equal(got["grid_a"], fe_set.coupling.coordinates)
    assert got["spoints"] == list(range(1001, 1001 + fe_set.n_modes))
