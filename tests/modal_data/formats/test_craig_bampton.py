"""The Craig–Bampton exports (OP4 ASCII/binary, DMIG, .mat) read back by readers we did not
write (pyyeti's op4 and bulk readers and its cb.cbcheck, scipy.io.loadmat), and the imports'
refusals, each with its reason."""

import dataclasses
import io

import numpy as np
import pytest
import scipy.io

from brm_kernel.errors import ModalDataError
from modal_data.formats import export, parse_formats, read_set
from modal_data.formats._pyyeti import pyyeti_module
from modal_data.formats.craig_bampton import A_GRID_ID, FIRST_SPOINT_ID, DofLayout, craig_bampton, from_craig_bampton
from modal_data.formats.dmig import dmig_text
from modal_data.formats.op4 import ascii_op4
from modal_data.io import read_modal_set, write_modal_set

pytest.importorskip("pyyeti")
ZETA = 0.02
DMIG_RTOL = 1e-10  # at least 10 significant digits per 16-character field


@pytest.fixture(scope="module")
def chain():
    from tests.fixtures.modal_sets import build_fe_set

    return build_fe_set(seed=3, n_modes=5)


@pytest.fixture(scope="module")
def cb(chain):
    return craig_bampton(chain, ZETA)


@pytest.fixture(scope="module")
def exported(tmp_path_factory, chain):
    d = tmp_path_factory.mktemp("cb")
    return {p.name.removeprefix(chain.name + "."): p for fmt in ("op4", "dmig", "mat")
            for p in export(chain, fmt, d, damping_ratio=ZETA)}


def test_craig_bampton_structure(chain, cb):
    n = chain.n_modes
    assert cb.mass.shape == (6 + n, 6 + n)
    np.testing.assert_array_equal(cb.mass[:6, :6], chain.M_AR)
    np.testing.assert_array_equal(cb.mass[6:, :6], chain.M_AE)
    np.testing.assert_array_equal(cb.mass[6:, 6:], np.eye(n))
    np.testing.assert_array_equal(np.diag(cb.stiffness)[6:], chain.omega_rad_s**2)
    assert not cb.stiffness[:6].any() and np.count_nonzero(cb.stiffness) == n
    np.testing.assert_allclose(np.diag(cb.damping)[6:], 2 * ZETA * chain.omega_rad_s, rtol=1e-15)
    assert cb.dof_table[:6].tolist() == [[A_GRID_ID, c] for c in range(1, 7)]
    assert cb.dof_table[6:, 0].tolist() == list(range(FIRST_SPOINT_ID, FIRST_SPOINT_ID + n))


@pytest.mark.parametrize("name", ["op4", "binary.op4"])
def test_op4_read_back_by_pyyeti_exactly(exported, cb, name):
    op4 = pyyeti_module("nastran.op4")
    got = op4.read(str(exported[name]), into="dct")
    for key, want in (("maa", cb.mass), ("kaa", cb.stiffness), ("baa", cb.damping)):
        np.testing.assert_array_equal(got[key], want)
    np.testing.assert_array_equal(got["doftab"], cb.dof_table)
    np.testing.assert_array_equal(got["pointa"].ravel(), cb.point_a)


def test_dmig_read_back_by_pyyeti(exported, cb):
    bulk = pyyeti_module("nastran.bulk")
    got = bulk.rddmig(str(exported["dmig"]), square=True)
    got = {k.upper(): v for k, v in got.items()}
    assert sorted(got) == ["BAAX", "KAAX", "MAAX"]
    index = got["MAAX"].index.tolist()
    assert [tuple(r) for r in cb.dof_table.tolist()] == index
    for key, want in (("MAAX", cb.mass), ("KAAX", cb.stiffness), ("BAAX", cb.damping)):
        a = got[key].reindex(index=index, columns=index, fill_value=0.0).to_numpy()
        np.testing.assert_allclose(a, want, rtol=DMIG_RTOL, atol=DMIG_RTOL * np.abs(want).max())
    grids = bulk.rdgrids(str(exported["dmig"]))
    np.testing.assert_array_equal(grids[0, [0, 2, 3, 4]], [A_GRID_ID, *cb.point_a])


@pytest.mark.filterwarnings("ignore:k >= N:RuntimeWarning")  # pyyeti falls back to a dense eigh
@pytest.mark.parametrize("name", ["op4", "binary.op4", "dmig"])
def test_cbcheck_on_read_back_gives_our_numbers(exported, chain, name):
    """pyyeti's Craig–Bampton checker on the matrices as its own reader returns them: the 6×6
    rigid mass (geometry- and eigen-based), the fixed-base frequencies, the effective-mass
    fractions to 1e-9."""
    if name == "dmig":
        df = {k.upper(): v for k, v in pyyeti_module("nastran.bulk").rddmig(str(exported[name]), square=True).items()}
        index = df["MAAX"].index
        M, K = (df[k].reindex(index=index, columns=index, fill_value=0.0).to_numpy() for k in ("MAAX", "KAAX"))
    else:
        d = pyyeti_module("nastran.op4").read(str(exported[name]), into="dct")
        M, K = d["maa"], d["kaa"]
    cb_mod, n2p = pyyeti_module("cb"), pyyeti_module("nastran.n2p")
    uset = n2p.addgrid(None, A_GRID_ID, "b", 0, list(chain.coupling.coordinates), 0)
    options = np.get_printoptions()
    try:
        r = cb_mod.cbcheck(io.StringIO(), M, K, np.arange(6), np.arange(6), uset=uset)
    finally:
        np.set_printoptions(**options)
    scale = np.abs(chain.M_AR).max()
    for rb in (r.rbg, r.rbe):
        np.testing.assert_allclose(rb.T @ r.m @ rb if rb.shape[0] == r.m.shape[0] else rb.T @ r.m[:6, :6] @ rb,
                                   chain.M_AR, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(r.cb_frq, chain.frequencies_hz, rtol=1e-9)
    np.testing.assert_allclose(r.effmass_percent.to_numpy() / 100.0, chain.effective_mass_fraction["per_mode"],
                               rtol=0, atol=1e-9)


def test_mat_round_trip_by_loadmat(exported, cb, chain):
    got = scipy.io.loadmat(str(exported["mat"]))
    for key, want in (("MAA", cb.mass), ("KAA", cb.stiffness), ("BAA", cb.damping), ("DOFTAB", cb.dof_table)):
        np.testing.assert_array_equal(got[key], want)
    np.testing.assert_array_equal(got["POINTA"].ravel(), cb.point_a)
    np.testing.assert_array_equal(got["damping_ratio"].ravel(), np.full(chain.n_modes, ZETA))
    assert str(got["units"][0]).startswith("SI: kg, m, s")
    assert str(got["body"][0]) == chain.body and str(got["name"][0]) == chain.name
    assert str(got["dof_names"][0]) == "tx ty tz rx ry rz"


@pytest.mark.parametrize("name", ["op4", "binary.op4", "dmig", "mat"])
def test_import_gives_our_set_back(exported, chain, tmp_path, name):
    s = read_set(exported[name], body=chain.body, units="SI")
    exact = name != "dmig"
    tol = 0.0 if exact else DMIG_RTOL
    assert s.source == name.split(".")[-1] and s.model == "craig_bampton" and s.name == f"{chain.body}.{s.source}"
    np.testing.assert_allclose(s.frequencies_hz, chain.frequencies_hz, rtol=tol + 1e-15)
    np.testing.assert_allclose(s.M_AE, chain.M_AE, rtol=0, atol=tol * np.abs(chain.M_AE).max() + 1e-15)
    np.testing.assert_allclose(s.M_AR, chain.M_AR, rtol=0, atol=tol * np.abs(chain.M_AR).max() + 1e-15)
    np.testing.assert_allclose(s.provenance["damping_ratio"], ZETA, rtol=1e-9)
    assert s.coupling.coordinates == chain.coupling.coordinates
    # an imported set is a valid modal set: it is written and read back by our own reader
    back = read_modal_set(write_modal_set(tmp_path, s))
    np.testing.assert_array_equal(back.M_AE, s.M_AE)


def _pair(chain):
    cb = craig_bampton(chain)
    return cb.mass.copy(), cb.stiffness.copy(), cb.dof_table.copy()


def _refused(match, **kw):
    with pytest.raises(ModalDataError, match=match) as e:
        from_craig_bampton(**{"source": "op4", "body": "transmitter", "units": "SI", "point_a": (0, 0, 0), **kw})
    assert "\n" not in str(e.value)
    return str(e.value)


def test_refuses_missing_interface_dof(chain):
    M, K, t = _pair(chain)
    keep = np.r_[0:4, 5:len(t)]  # drop A's component 5 (ry)
    msg = _refused("interface DOF missing", mass=M[np.ix_(keep, keep)], stiffness=K[np.ix_(keep, keep)], table=t[keep])
    assert "components [5]" in msg


def test_refuses_non_symmetric_mass(chain):
    M, K, t = _pair(chain)
    M[7, 0] *= 1.01
    _refused("mass: is not symmetric", mass=M, stiffness=K, table=t)


def test_refuses_non_diagonal_modal_stiffness(chain):
    M, K, t = _pair(chain)
    K[6, 7] = K[7, 6] = 0.01 * K[7, 7]
    _refused("modal stiffness is not diagonal", mass=M, stiffness=K, table=t)


def test_refuses_interface_stiffness(chain):
    M, K, t = _pair(chain)
    K[0, 0] = K[7, 7]
    _refused("interface stiffness", mass=M, stiffness=K, table=t)


def test_refuses_non_identity_modal_mass_unless_normalized(chain):
    M, K, t = _pair(chain)
    m = np.linspace(2.0, 3.0, chain.n_modes)  # scale each modal coordinate q = √m q'
    S = np.diag(np.r_[np.ones(6), np.sqrt(m)])
    M2, K2 = S @ M @ S, S @ K @ S
    _refused("modal mass is not identity", mass=M2, stiffness=K2, table=t)
    s = from_craig_bampton(M2, K2, t, source="op4", body="transmitter", units="SI", point_a=(0, 0, 0), normalize=True)
    np.testing.assert_allclose(s.frequencies_hz, chain.frequencies_hz, rtol=1e-13)
    np.testing.assert_allclose(np.abs(s.M_AE), np.abs(chain.M_AE), rtol=1e-13, atol=1e-12)
    assert "rescaled" in s.provenance["normalized"]


@pytest.mark.parametrize("units, match", [(None, "units: missing.*--units NAME"), ("", "units: missing"),
                                          ("US: lbf, in, s", "unit system 'US' is not known; allowed: SI, mm-t-s, "
                                                             "in-lbf-s"),
                                          ("cgs", "'cgs' is not known")])
def test_refuses_missing_or_foreign_units(chain, units, match):
    M, K, t = _pair(chain)
    _refused(match, mass=M, stiffness=K, table=t, units=units)


def test_op4_without_units_refused_with_reason(exported, chain):
    with pytest.raises(ModalDataError, match="units: missing") as e:
        read_set(exported["op4"], body=chain.body)
    assert exported["op4"].name in str(e.value)


def test_dmig_states_its_units_and_body(cb):
    text = dmig_text(cb)
    assert "$ UNITS: SI" in text and f"$ BODY: {cb.body}" in text and "K2GG = KAAX" in text
    assert max(len(line) for line in text.splitlines() if not line.startswith("$")) <= 72


def test_op4_ascii_header_is_nastran_form(cb):
    first = ascii_op4({"MAA": cb.mass}).decode().splitlines()[0]
    n = cb.mass.shape[0]
    assert first == f"{n:8d}{n:8d}{6:8d}{2:8d}MAA     1P,3E23.16"


def test_parse_formats():
    assert parse_formats("all") == ("op4", "dmig", "mat", "extse", "mbdyn", "uff", "vtu", "exudyn")
    assert parse_formats("mat,op4") == ("op4", "mat") and parse_formats("") == ()
    with pytest.raises(ModalDataError, match="--format: 'stl' is not allowed"):
        parse_formats("op4,stl")


def test_pyyeti_import_leaves_numpy_print_options(tmp_path):
    before = np.get_printoptions()
    pyyeti_module("cb")
    assert np.get_printoptions() == before


def test_export_renumbered_layout_reads_back(tmp_path, fe_set):
    """--interface-grid 7 --spoint-start 2001 --interface-components 456123: every NASTRAN file
    names the new ids (pyyeti's readers), and each reads back to the same set."""
    from brm.__main__ import main
    src = write_modal_set(tmp_path, fe_set)
    out = tmp_path / "x"
    assert main(["export", str(src), "--format", "op4,dmig,mat,extse", "--out", str(out), "--interface-grid", "7",
                 "--spoint-start", "2001", "--interface-components", "456123"]) == 0
    n, stem = fe_set.n_modes, out / fe_set.name
    bulk, op4 = pyyeti_module("nastran.bulk"), pyyeti_module("nastran.op4")
    doftab = op4.read(f"{stem}.op4", into="dct")["doftab"].astype(int)  # pyyeti lower-cases the names
    np.testing.assert_array_equal(doftab, [[7, c] for c in (4, 5, 6, 1, 2, 3)] + [[2001 + k, 0] for k in range(n)])
    assert bulk.rdgrids(f"{stem}.dmig")[0, 0] == 7
    assert sorted(bulk.rddmig(f"{stem}.dmig", ["MAAX"])["maax"].columns.get_level_values(0).unique()) == \
        [7] + [2001 + k for k in range(n)]
    np.testing.assert_array_equal(bulk.rdextrn(f"{stem}.extse.pch"),
                                  [[7, c] for c in range(1, 7)] + [[2001 + k, 0] for k in range(n)])
    for suffix in ("op4", "binary.op4", "dmig", "mat", "extse.asm"):
        back = read_set(f"{stem}.{suffix}", body="transmitter", units="SI")
        np.testing.assert_allclose(back.M_AE, fe_set.M_AE, rtol=0, atol=1e-10 * np.abs(fe_set.M_AE).max())
        np.testing.assert_allclose(back.M_AR, fe_set.M_AR, rtol=0, atol=1e-10 * np.abs(fe_set.M_AR).max())
        assert back.provenance["interface_grid"] == 7 and back.provenance["modal_dof_ids"][0] == 2001


@pytest.mark.parametrize("kwargs, option", [({"interface_grid": 0}, "--interface-grid"),
                                            ({"spoint_start": 2.5}, "--spoint-start"),
                                            ({"components": "12345"}, "--interface-components")])
def test_dof_layout_refuses_bad_values(kwargs, option):
    with pytest.raises(ModalDataError, match=option):
        DofLayout(**kwargs)
    with pytest.raises(ModalDataError, match="--spoint-start"):
        DofLayout(interface_grid=1005).table(10)  # 1005 is inside SPOINT 1001-1010


# Units: the conversion against pyyeti's own (cb.cbconvert, length and mass factors), and each
# file read back by our reader to the SI set.
PYYETI_CONVERSION = {"mm-t-s": (1e3, 1e-3), "in-lbf-s": (1 / 0.0254, 0.0254 / 4.4482216152605)}


@pytest.mark.parametrize("system", ["mm-t-s", "in-lbf-s"])
def test_export_in_nastran_units_reads_back_to_si(tmp_path, fe_set, system):
    from modal_data.formats.units import UNIT_SYSTEMS
    fe_set = dataclasses.replace(fe_set, coupling=dataclasses.replace(fe_set.coupling, coordinates=(0.125, -0.25, 0.5)))
    out = tmp_path / "x"
    out.mkdir()
    for fmt in ("op4", "dmig", "mat", "extse"):
        export(fe_set, fmt, out, damping_ratio=0.01, units=system)
    stem = out / fe_set.name
    found = pyyeti_module("nastran.op4").read(f"{stem}.op4", into="dct")  # pyyeti reads, pyyeti converts
    si = craig_bampton(fe_set, 0.01)
    length, mass = PYYETI_CONVERSION[system]
    cb = pyyeti_module("cb")
    for name, ours in (("maa", si.mass), ("kaa", si.stiffness), ("baa", si.damping)):
        np.testing.assert_allclose(found[name], cb.cbconvert(ours, np.arange(6), (length, mass)),
                                   rtol=1e-12, atol=1e-12 * np.abs(found[name]).max())
        np.testing.assert_allclose(cb.cbconvert(found[name], np.arange(6), (1 / length, 1 / mass)), ours,
                                   rtol=1e-12, atol=1e-12 * np.abs(ours).max())
    np.testing.assert_allclose(found["pointa"].ravel(), np.asarray(fe_set.coupling.coordinates) * length, rtol=1e-15)
    assert f"$ UNITS: {UNIT_SYSTEMS[system].text}" in (out / f"{fe_set.name}.dmig").read_text()
    for suffix in ("op4", "dmig", "mat", "extse.asm"):
        back = read_set(f"{stem}.{suffix}", body="transmitter", units=system if suffix == "op4" else None)
        assert back.provenance["converted_to_SI"].startswith(f"from {system}")
        np.testing.assert_allclose(back.M_AE, fe_set.M_AE, rtol=0, atol=1e-10 * np.abs(fe_set.M_AE).max())
        np.testing.assert_allclose(back.M_AR, fe_set.M_AR, rtol=0, atol=1e-10 * np.abs(fe_set.M_AR).max())
        np.testing.assert_allclose(back.omega_rad_s, fe_set.omega_rad_s, rtol=1e-12)
        # pyyeti's GRID*: 8 decimals of the file's unit; DMIG's 16-character fields: ~12 digits
        tol = 0.5e-8 / length if suffix == "extse.asm" else 1e-12
        np.testing.assert_allclose(back.coupling.coordinates, fe_set.coupling.coordinates, rtol=0, atol=tol)
        np.testing.assert_allclose(back.provenance["damping_ratio"], 0.01, rtol=1e-9)


def test_unknown_unit_system_refused_by_name(tmp_path, written_fe_set, capsys):
    from brm.__main__ import main
    assert main(["export", str(written_fe_set), "--format", "op4", "--out", str(tmp_path / "x"),
                 "--units", "cgs"]) == 2
    err = capsys.readouterr().err
    assert "--units: unit system 'cgs' is not known; allowed: SI, mm-t-s, in-lbf-s" in err
    assert not list((tmp_path / "x").glob("*.op4"))


# ------------------------- issue 22 item 8: an import passes the checks of our sets or is refused

def _mat_file(tmp_path, cb, name, **changes):
    from modal_data.formats.matlab import mat_variables
    variables = {**mat_variables(cb), **changes}
    path = tmp_path / f"{name}.mat"
    scipy.io.savemat(path, variables)
    return path


def _op4_file(tmp_path, cb, name, **changes):
    from modal_data.formats.op4 import _matrices
    path = tmp_path / f"{name}.op4"
    path.write_bytes(ascii_op4({**_matrices(cb), **changes}))
    return path


def _coupling_x10(cb):
    m = cb.mass.copy()
    m[6:, :6] *= 10.0
    m[:6, 6:] *= 10.0
    return m


def _nan_in_table(cb):
    t = cb.dof_table.astype(float)
    t[7, 0] = np.nan
    return t


def _odd_table(cb):
    return np.r_[cb.dof_table.ravel(), 7.0][None, :].astype(float)


IMPORT_CASES = {  # name: (changes from the good model, key named, words of the reason)
    "M_AE x10": (lambda cb: {"MAA": _coupling_x10(cb)}, "M_AE", "Σ effective mass exceeds M_AR"),
    "NaN in DOFTAB": (lambda cb: {"DOFTAB": _nan_in_table(cb)}, "dof_table", "row 8 is [nan, 0.0]"),
    "POINTA of 2": (lambda cb: {"POINTA": np.array([[0.0, 0.0]])}, "point_a", "3 finite coordinates"),
    "DOFTAB odd": (lambda cb: {"DOFTAB": _odd_table(cb)}, "dof_table", "(id, component) pairs"),
}
MAT_ONLY_CASES = {
    "complex MAA": (lambda cb: {"MAA": cb.mass + 1e-3j * np.eye(cb.mass.shape[0])}, "mass", "is complex"),
    "MAA a string": (lambda cb: {"MAA": "hello"}, "mass", "expected a real"),
    "MAA a struct": (lambda cb: {"MAA": {"a": 1.0}}, "mass", "expected a real"),
}


@pytest.mark.parametrize("case", list(IMPORT_CASES) + list(MAT_ONLY_CASES))
def test_a_bad_mat_import_is_refused_naming_the_check(tmp_path, cb, case):
    change, key, reason = {**IMPORT_CASES, **MAT_ONLY_CASES}[case]
    path = _mat_file(tmp_path, cb, "bad", **change(cb))
    with _no_warnings():
        with pytest.raises(ModalDataError) as info:
            read_set(path, body=cb.body, units="SI")
    assert info.value.key == f"mat.{key}" and reason in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("case", list(IMPORT_CASES))
def test_a_bad_op4_import_is_refused_naming_the_check(tmp_path, cb, case):
    change, key, reason = IMPORT_CASES[case]
    path = _op4_file(tmp_path, cb, "bad", **change(cb))
    with _no_warnings():
        with pytest.raises(ModalDataError) as info:
            read_set(path, body=cb.body, units="SI")
    assert info.value.key == f"op4.{key}" and reason in str(info.value)


def _no_warnings():
    import warnings
    from contextlib import contextmanager

    @contextmanager
    def block():
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a numpy warning on stderr is not a refusal
            yield
    return block()


def test_a_sparse_mat_import_reads_as_the_dense_one(tmp_path, cb):
    import scipy.sparse
    dense = read_set(_mat_file(tmp_path, cb, "dense"), body=cb.body, units="SI")
    sparse = read_set(_mat_file(tmp_path, cb, "sparse", MAA=scipy.sparse.csc_matrix(cb.mass)), body=cb.body, units="SI")
    np.testing.assert_array_equal(sparse.M_AE, dense.M_AE)


@pytest.mark.parametrize("content, reason", [
    (lambda good: good[:300], "not a readable MAT file"),
    (lambda good: b"MATLAB 7.3 MAT-file, HDF5 schema 1.00 .".ljust(116) + b"\0" * 8 + b"\x00\x02IM" + b"\0" * 600,
     "MATLAB 7.3 (HDF5)"),
])
def test_a_truncated_or_hdf5_mat_is_refused(tmp_path, cb, content, reason):
    good = _mat_file(tmp_path, cb, "good").read_bytes()
    path = tmp_path / "bad.mat"
    path.write_bytes(content(good))
    with pytest.raises(ModalDataError) as info:
        read_set(path, body=cb.body, units="SI")
    assert reason in str(info.value)


def test_an_empty_op4_is_refused(tmp_path, cb):
    path = tmp_path / "empty.op4"
    path.write_bytes(b"")
    with pytest.raises(ModalDataError, match="op4.file: not a readable OUTPUT4 file"):
        read_set(path, body=cb.body, units="SI")


@pytest.mark.parametrize("suffix", [".op4", ".mat", ".dmig", ".json"])
def test_a_huge_file_is_refused_by_its_size_before_reading(tmp_path, suffix):
    """A 4 GiB file was read whole and reported as unreadable; it is refused by size first
    (a sparse file: no disk is used)."""
    path = tmp_path / f"huge{suffix}"
    with open(path, "wb") as f:
        f.truncate(4 * 2**30)
    with pytest.raises(ModalDataError, match=r"is 4294967296 bytes; at most \d+ allowed \(refused before reading\)"):
        read_set(path, body="transmitter", units="SI")
