"""The NASTRAN external superelement package (``.asm`` + ``.pch`` + ``.op4``): read back by
pyyeti's own readers (``asm2uset``, ``rdextrn``, ``op4.read``) and checked with ``cb.cbcheck``
on what they read; read back by pyNastran (its own venv, as test_pynastran.py) where
``BRM_PYNASTRAN_PYTHON`` is set (SEBULK, SECONCT, GRID, SPOINT of the ``.asm``; ASET1, QSET1
of the ``.pch``; the OP4: pyNastran 1.4.1 lists EXTRN among its unsupported cards, so the
EXTRN order is pyyeti's check); our reader round-trips the set; a package without its
``.pch`` is refused naming the file."""

import io
import json
import os
import subprocess

import numpy as np
import pytest

from brm_kernel.errors import ModalDataError
from modal_data.formats import export, read_set
from tests.fixtures.extras import needs_pyyeti

pytestmark = needs_pyyeti
ZETA = 0.02


@pytest.fixture
def package(tmp_path, fe_set):
    paths = export(fe_set, "extse", tmp_path, damping_ratio=ZETA)
    return {p.suffix: p for p in paths}


def test_pyyeti_reads_the_package_and_cbcheck_passes(package, fe_set):
    from modal_data.formats._pyyeti import pyyeti_module
    bulk, op4, cb = (pyyeti_module(m) for m in ("nastran.bulk", "nastran.op4", "cb"))
    uset, _, bset = bulk.asm2uset(str(package[".asm"]))  # the .asm's GRID, EXTRN from the .pch beside it
    extrn = bulk.rdextrn(str(package[".pch"]))
    mats = op4.read(str(package[".op4"]), into="dct")
    n = fe_set.n_modes
    np.testing.assert_array_equal(extrn, [[1, c] for c in range(1, 7)] + [[1001 + k, 0] for k in range(n)])
    np.testing.assert_array_equal(np.flatnonzero(bset), np.arange(6))
    np.testing.assert_array_equal(uset.iloc[0][["x", "y", "z"]].to_numpy(float), fe_set.coupling.coordinates)
    M, K, B = mats["maa"], mats["kaa"], mats["baa"]
    np.testing.assert_array_equal(M[:6, :6], fe_set.M_AR)  # binary doubles: exact
    np.testing.assert_array_equal(M[6:, :6], fe_set.M_AE)
    np.testing.assert_array_equal(np.diag(K)[6:], fe_set.omega_rad_s**2)
    np.testing.assert_allclose(np.diag(B)[6:], 2 * ZETA * fe_set.omega_rad_s, rtol=1e-15)
    text = io.StringIO()
    r = cb.cbcheck(text, M, K, np.flatnonzero(bset), np.arange(6), uset=uset.iloc[:6])
    report = text.getvalue()
    assert "Mass matrix is symmetric." in report and "Mass matrix is positive-definite." in report
    for line in report.splitlines():
        if line.strip().startswith("Maximum") and "(should be zero)" in line:
            assert line.rstrip().endswith("Okay"), line
    np.testing.assert_allclose(r.cb_frq, fe_set.frequencies_hz, rtol=1e-12)
    rbg = np.vstack([r.rbg, np.zeros((fe_set.n_modes, 6))])  # geometry-based: b-set rows only
    for rb in (r.rbs, rbg, r.rbe):  # stiffness-, geometry- and eigen-based rigid-body modes
        np.testing.assert_allclose(rb.T @ M @ rb, fe_set.M_AR, rtol=0, atol=1e-9 * np.abs(fe_set.M_AR).max())
    ours = 100 * fe_set.M_AE**2 / np.diag(fe_set.M_AR)  # effective mass about A, % of M_AR[j, j]
    np.testing.assert_allclose(r.effmass_percent.to_numpy(), ours, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("suffix", [".asm", ".pch", ".op4"])
def test_read_set_round_trips_from_any_of_the_three(package, fe_set, suffix):
    s = read_set(package[suffix], body="transmitter")
    assert s.source == "extse" and s.provenance["interface_grid"] == 1
    np.testing.assert_array_equal(s.M_AE, fe_set.M_AE)
    np.testing.assert_array_equal(s.M_AR, fe_set.M_AR)
    np.testing.assert_allclose(s.omega_rad_s, fe_set.omega_rad_s, rtol=1e-15)
    np.testing.assert_allclose(s.provenance["damping_ratio"], ZETA, rtol=1e-12)


def test_title_and_units_lines(package):
    for suffix in (".asm", ".pch"):
        lines = package[suffix].read_text().splitlines()
        assert lines[0].startswith("$ UNITS: SI") and lines[1] == "$ BODY: transmitter"
        assert lines[2].startswith(f"$ {package[suffix].stem.upper()} ")  # not pyyeti's temporary path


def test_missing_pch_is_refused(package):
    package[".pch"].unlink()
    with pytest.raises(ModalDataError, match=r"extse.pch: missing.*\.extse\.pch"):
        read_set(package[".asm"], body="transmitter")


PYNASTRAN = os.environ.get("BRM_PYNASTRAN_PYTHON")
SCRIPT = r"""
import json, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
from pyNastran.bdf.bdf import BDF
from pyNastran.op4.op4 import read_op4
asm, pch, op4 = sys.argv[1:4]
out = {}
model = BDF(debug=None)
model.read_bdf(asm, punch=True, xref=False)
out["sebulk"] = sorted(model.csuper.keys()) + sorted(model.sebulk.keys())
out["grid_a"] = model.nodes[1].xyz.tolist()
out["spoints_asm"] = sorted(int(s) for s in model.spoints)
text = open(pch).read().split("BEGIN SUPER", 1)[1].split("\n", 1)[1]
se = BDF(debug=None)
se.read_bdf(__import__("io").StringIO(text), punch=True, xref=False)
out["aset"] = sorted(int(i) for a in se.asets for i in a.node_ids)
out["qset"] = sorted(int(i) for q in se.qsets for i in q.node_ids)
d = read_op4(op4, debug=False)
for k in ("MAA", "KAA", "BAA"):
    out[k] = np.asarray(d[k].data).tolist()
print(json.dumps(out))
"""


@pytest.mark.skipif(not PYNASTRAN, reason="BRM_PYNASTRAN_PYTHON (a python with pyNastran) not set")
def test_pynastran_reads_the_package(package, fe_set):
    r = subprocess.run([PYNASTRAN, "-c", SCRIPT, str(package[".asm"]), str(package[".pch"]), str(package[".op4"])],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    n = fe_set.n_modes
    np.testing.assert_array_equal(got["grid_a"], fe_set.coupling.coordinates)
    assert got["spoints_asm"] == list(range(1001, 1001 + n)) and 101 in got["sebulk"]
    assert got["aset"] == [1] and got["qset"] == list(range(1001, 1001 + n))
    M = np.array(got["MAA"])
    np.testing.assert_array_equal(M[:6, :6], fe_set.M_AR)
    np.testing.assert_array_equal(M[6:, :6], fe_set.M_AE)
    np.testing.assert_array_equal(np.diag(got["KAA"])[6:], fe_set.omega_rad_s**2)
