"""report/index.html: the report as one self-contained web page, written beside report.md.

The page is ``report.md`` itself, converted section by section (same order, same numbers, the
tables made sortable), with every figure of the Markdown redrawn interactively from the run's
own results (plotly.js, inlined from the plotly wheel) and two mode viewers:

- cantilever: body, model and mode of each FE set, the deformed mesh animated, coloured by
  |u|, with its frequency, type and effective-mass share and the clamped nodes drawn;
- assembled spacecraft: over the gimbal angle α, each converged free-free root (section 6)
  expanded onto both meshes by Eq 12, 15–18 (:mod:`brm_dyn.freefree.expansion`: the rigid motion at B*
  through each body's T(α) and Φ_R, plus its Φ_E), and at the full FE model's angles its own
  shape (:func:`brm.studies.truth.free_free_truth`) with the MAC of the pair.

Everything is inline (JavaScript, CSS, data): the page makes no network request and works from
``file://``. Shapes are drawn on the element corner nodes of each mesh's surface (mid-side
nodes left out, faces flat; the beam as its centreline with a rigid tube section around it);
the page says so. Node-level arrays travel as base64 float32; the page forms the displayed
shape as the linear combination Φ_R U_A + Φ_E q of those arrays with the coefficients
computed here, at every angle of the run's α grid.
"""

import base64
import html
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from plotly.offline import get_plotlyjs

from brm_dyn.freefree.expansion import expand_modes
from brm_dyn.spacecraft.layout import BODIES
from brm.report import plots
from brm.report.control_section import figure18_table, threshold_table
from brm.report.inputs import ReportInputs

ASSETS = Path(__file__).with_name("web_assets")
PAGE = "index.html"
# hexahedron (VTK/meshio corner order): the six faces by corner index
HEX_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
TUBE_SIDES = 16  # points around the beam's drawn tube section
# plotly.js (~4.6 MB) and the page's script run after the text's first paint, from their inline
# text/plain blocks (an inline script element: no request)
BOOT = ("requestAnimationFrame(function () { setTimeout(function () { ['brm-plotly', 'brm-page'].forEach("
        "function (id) { var s = document.createElement('script'); s.textContent = "
        "document.getElementById(id).textContent; document.body.appendChild(s); }); }, 0); });")


def _json_safe(obj):
    """``obj`` with every non-finite float as None (JSON has no NaN; plotly draws None as a gap)."""
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        if all(type(v) is float for v in obj):  # the common case, a curve: no recursion
            return [v if math.isfinite(v) else None for v in obj]
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, (np.integer, np.bool_)):
        return obj.item()
    return obj


def _b64(a, dtype=np.float32) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


@dataclass(frozen=True)
class DisplayMesh:
    """What the page draws of one mesh: ``points`` (P, 3) body frame (m), ``triangles`` (T, 3)
    into them, ``centreline`` (indices, beam only), ``clamped`` (indices of the attachment
    region's nodes). ``nodes`` (P,) the mesh node each point follows and ``offsets`` (P, 3) its
    position relative to that node (non-zero on the beam's tube only, moved rigidly with the
    node's rotation)."""

    points: np.ndarray
    triangles: np.ndarray
    centreline: np.ndarray | None
    clamped: np.ndarray
    nodes: np.ndarray
    offsets: np.ndarray
    note: str

    def project(self, field: np.ndarray) -> np.ndarray:
        """Nodal fields (..., n_nodes, n_comp) → displacement of the drawn points (..., P, 3):
        u + θ × offset (θ only where the nodes carry rotations)."""
        u = field[..., self.nodes, :3]
        if field.shape[-1] == 6 and np.any(self.offsets):
            u = u + np.cross(field[..., self.nodes, 3:], self.offsets)
        return u


def display_mesh(modal_set) -> DisplayMesh:
    """The surface drawn for an FE set (module docstring): boundary faces of the hexahedra,
    the shell's elements, or the beam's tube."""
    s = modal_set.shapes
    region = np.asarray(modal_set.attachment.get("region_nodes", []), dtype=np.int64)
    n_mesh = s.points.shape[0]
    if s.cell_type == "line":
        order = np.argsort(s.points[:, 2], kind="stable")
        radius = 0.5 * modal_set.geometry["outer_diameter"]
        t = 2 * np.pi * np.arange(TUBE_SIDES) / TUBE_SIDES
        ring = radius * np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
        nodes = np.concatenate([np.repeat(order, TUBE_SIDES), order])
        offsets = np.concatenate([np.tile(ring, (order.size, 1)), np.zeros((order.size, 3))])
        a = np.arange(order.size - 1)[:, None] * TUBE_SIDES
        j = np.arange(TUBE_SIDES)[None, :]
        p00, p01 = a + j, a + (j + 1) % TUBE_SIDES
        p10, p11 = p00 + TUBE_SIDES, p01 + TUBE_SIDES
        tri = np.concatenate([np.stack([p00, p01, p11], -1).reshape(-1, 3),
                              np.stack([p00, p11, p10], -1).reshape(-1, 3)])
        centre = np.arange(order.size) + order.size * TUBE_SIDES
        where = {int(n): i for i, n in enumerate(order)}
        clamped = np.array([centre[where[int(n)]] for n in region], dtype=np.int64)
        note = (f"beam: the centreline's {order.size} nodes and a tube of outer radius {radius:g} m drawn "
                f"around it ({TUBE_SIDES} points per section, moved rigidly with each node's rotation)")
        return DisplayMesh(s.points[nodes] + offsets, tri, centre, clamped, nodes, offsets, note)
    if s.cell_type.startswith("hexahedron"):
        faces = s.cells[:, :8][:, HEX_FACES].reshape(-1, 4)
        key = np.sort(faces, axis=1)
        _, first, count = np.unique(key, axis=0, return_index=True, return_counts=True)
        quads = faces[np.sort(first[count == 1])]
        what = "the surface faces of the hex20 elements"
    else:
        quads = s.cells[:, :4]
        what = "the shell elements"
    nodes = np.unique(np.concatenate([quads.ravel(), region]))
    index = np.full(n_mesh, -1, dtype=np.int64)
    index[nodes] = np.arange(nodes.size)
    q = index[quads]
    tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    note = (f"{what}, drawn flat on their corner nodes: {nodes.size} of the mesh's {n_mesh} nodes "
            "(mid-side nodes not drawn)")
    return DisplayMesh(s.points[nodes], tri, None, index[region], nodes, np.zeros((nodes.size, 3)), note)


def _mesh_data(modal_set, mesh: DisplayMesh) -> dict:
    s = modal_set.shapes
    emf = modal_set.effective_mass_fraction.get("per_mode")
    return {"key": modal_set.name, "body": modal_set.body, "model": modal_set.model,
            "n_modes": modal_set.n_modes, "n_points": int(mesh.points.shape[0]),
            "length_m": float(modal_set.geometry["length"]),
            "frequencies_hz": [float(f) for f in modal_set.frequencies_hz],
            "mode_types": list(modal_set.mode_types),
            "mass_share": None if emf is None else np.round(np.asarray(emf, float), 6).tolist(),
            "points": _b64(mesh.points), "triangles": _b64(mesh.triangles, np.uint32),
            "centreline": None if mesh.centreline is None else mesh.centreline.tolist(),
            "clamped": mesh.clamped.tolist(),
            "phi_E": _b64(mesh.project(s.phi_E)), "phi_R": _b64(mesh.project(s.phi_R)), "note": mesh.note}


def _assembled_data(inp: ReportInputs, model: str, meshes: dict) -> dict | None:
    """The assembled viewer's data of one model: per angle and converged root, each body's
    Eq 15 coefficients (q, U_A) and placement, and the full model's shapes at its angles."""
    truth = inp.truth.get(model)
    result = inp.freefree[model]
    if truth is None or result.modes is None or not truth.converged_roots.size:
        return None
    roots = truth.converged_roots
    sets = {b: inp.sets[(b, model)] for b in BODIES}
    n_modes = {b: sets[b].n_modes for b in BODIES}
    motion = expand_modes(result.modes[:, :, roots], inp.layout, result.alpha_rad, n_modes)
    n_alpha = result.alpha_rad.size
    coeff = np.zeros((n_alpha, roots.size, 2, max(n_modes.values()) + 6))
    placement = np.zeros((n_alpha, 2, 12))
    for bi, b in enumerate(BODIES):
        coeff[:, :, bi, :n_modes[b]] = motion[b].q
        coeff[:, :, bi, -6:] = motion[b].U_A
        placement[:, bi] = np.concatenate([motion[b].rotation.reshape(n_alpha, 9), motion[b].translation], axis=1)
    alpha_deg = np.degrees(result.alpha_rad)
    basis = {b: (meshes[b].project(sets[b].shapes.phi_E), meshes[b].project(sets[b].shapes.phi_R)) for b in BODIES}
    full = {}
    for a_deg, shapes in truth.full_shapes.items():
        on_grid = np.flatnonzero(np.isclose(alpha_deg, a_deg, rtol=0, atol=1e-9))
        if not on_grid.size:
            continue
        i = int(on_grid[0])
        cms = {b: motion[b].at(i).displacement(*basis[b])[0] for b in BODIES}  # (K, P, 3)
        rows = truth.truth[np.isclose(truth.truth["alpha_deg"], a_deg)].set_index("cms_root")
        per_root = []
        for r, k in enumerate(roots):
            fe = {b: meshes[b].project(shapes[b][k]) for b in BODIES}
            # the full mode's sign is arbitrary: shown with the synthesis's
            sign = np.sign(sum(float(np.sum(cms[b][r] * fe[b])) for b in BODIES)) or 1.0
            row = rows.loc[k + 1]
            per_root.append({"shape": [_b64(sign * fe[b]) for b in BODIES], "mac": float(row["mac"]),
                             "full_root": int(row["full_root"]),
                             "full_hz": float(row["full_hz"]) * inp.cfg.frequency_scale})
        full[str(i)] = per_root
    ids = truth.ids[:, roots]
    return {"model": model, "sets": [sets[b].name for b in BODIES], "n_modes": [n_modes[b] for b in BODIES],
            "alpha_deg": np.round(alpha_deg, 9).tolist(), "roots": (roots + 1).tolist(),
            "frequencies_hz": np.round(result.frequencies_hz.real[:, roots], 9).tolist(),
            "stated_error_pct": np.round(truth.stated_error_pct[:, roots], 9).tolist(),
            "labels": [[f"mode id {int(k)}: {truth.labels[int(k)]}" for k in row] for row in ids],
            "coefficients": _b64(coeff), "stride": int(coeff.shape[-1]), "placement": _b64(placement),
            "full": full, "truth_angles_deg": sorted(float(a) for a in truth.full_shapes)}


# --- figures (plotly specs: {"data": [...], "layout": {...}}) -------------------------------

def _layout(title: str, x: str, y: str, **extra) -> dict:
    return {"title": {"text": title, "font": {"size": 14}}, "xaxis": {"title": {"text": x}},
            "yaxis": {"title": {"text": y}}, "hovermode": "closest", "margin": {"t": 50, "r": 20},
            "legend": {"font": {"size": 10}}, **extra}


def coupling_figure(inp: ReportInputs) -> dict:
    series = plots.coupling_series(inp.coupling)
    data = [{"type": "bar", "name": label, "x": list(range(1, len(v) + 1)), "y": [float(a) for a in v],
             "hovertemplate": f"{label}<br>mode %{{x}}: %{{y:.4g}} kg^½·m (computed, no stated error)<extra></extra>"}
            for label, v in series.items()]
    return {"data": data, "layout": _layout("Rigid-elastic coupling: FE (computed) vs Figure 14 (chosen by hand)",
                                            "mode", "‖M_AEO row (rx, ry, rz)‖ at B* (kg^½·m)",
                                            yaxis={"type": "log", "title": {"text": "‖M_AEO row (rx, ry, rz)‖ "
                                                                                     "at B* (kg^½·m)"}})}


def freefree_figure(inp: ReportInputs, model: str) -> dict:
    """Free-free roots over α: by tracked mode (converged solid, the rest grey dotted), the
    converged band shaded, the full FE model's roots marked; or, without the convergence
    study, every real root by sort order beside the cantilever frequencies."""
    scale = inp.cfg.frequency_scale
    result = inp.freefree[model]
    alpha = np.round(np.degrees(result.alpha_rad), 6).tolist()
    t = inp.truth.get(model)
    data = []
    if t is None:
        f = np.where(result.unstable, np.nan, result.frequencies_hz.real)
        for k in range(f.shape[1]):
            data.append({"type": "scatter", "mode": "lines", "name": f"root {k + 1}", "x": alpha,
                         "y": [None if np.isnan(v) else float(v) for v in f[:, k]],
                         "hovertemplate": f"root {k + 1}<br>α %{{x:.2f}}°: %{{y:.4f}} Hz (no convergence study "
                                          "for this model: no stated error)<extra></extra>"})
        for b in BODIES:
            hz = inp.sets[(b, model)].frequencies_hz * scale
            data.append({"type": "scatter", "mode": "markers", "name": f"cantilever {b}", "x": [182.0] * hz.size,
                         "y": hz.tolist(), "marker": {"symbol": "line-ew-open", "size": 12}})
        title = f"Free-free ({model}, rigid interface, S = {scale:g}): {f.shape[1]} elastic roots by sort order"
        return {"data": data, "layout": _layout(title, "gimbal angle α (deg)", "frequency (Hz)")}
    hz = t.hz * scale
    band = np.where(t.trusted, hz, 0.0).max(axis=1)  # top of the converged band at each angle
    data.append({"type": "scatter", "mode": "lines", "name": "converged band", "x": alpha, "y": band.tolist(),
                 "fill": "tozeroy", "line": {"width": 0}, "fillcolor": "rgba(60, 120, 200, 0.2)",
                 "hoverinfo": "skip"})
    for k, col, f, ok in plots.tracked_curves(hz, t.ids, t.trusted):
        err = t.stated_error_pct[np.arange(col.size), col]
        custom = [[int(c) + 1, i, float(e)] for i, (c, e) in enumerate(zip(col, err))]
        label = f"id {k}: {t.labels[k]}"
        hover = (f"mode {label}<br>α %{{x:.2f}}°: %{{y:.4f}} Hz, root %{{customdata[0]}}<br>"
                 "stated error %{customdata[2]:.2g} %<extra></extra>")
        data.append({"type": "scatter", "mode": "lines", "name": "not converged", "legendgroup": "nc",
                     "showlegend": bool(k == 0), "x": alpha, "y": [None if o else float(v) for v, o in zip(f, ok)],
                     "line": {"dash": "dot", "width": 1, "color": "#999"}, "customdata": custom,
                     "hovertemplate": hover})
        if ok.any():
            data.append({"type": "scatter", "mode": "lines", "name": label, "x": alpha,
                         "y": [float(v) if o else None for v, o in zip(f, ok)], "customdata": custom,
                         "meta": {"model": model}, "hovertemplate": hover})
    if not t.truth.empty:
        shown = t.truth[t.truth["cms_root"].isin(t.converged_roots + 1)]
        data.append({"type": "scatter", "mode": "markers", "name": "full FE model", "x": shown["alpha_deg"].tolist(),
                     "y": (shown["full_hz"] * scale).tolist(), "marker": {"symbol": "x", "size": 7, "color": "black"},
                     "customdata": [[int(r), int(np.argmin(np.abs(np.degrees(t.alpha_rad) - a))), float(m)]
                                    for r, a, m in zip(shown["cms_root"], shown["alpha_deg"], shown["mac"])],
                     "hovertemplate": "full FE model, α %{x:g}°: %{y:.4f} Hz (no modal reduction)<br>paired with "
                                      "root %{customdata[0]}, MAC %{customdata[2]:.4f}<extra></extra>"})
    title = (f"Free-free ({model}, rigid interface, S = {scale:g}) by tracked mode; converged up to "
             f"{t.trusted_up_to_hz * scale:.2f} Hz. Click a point to open that mode in the viewer")
    return {"data": data, "layout": _layout(title, "gimbal angle α (deg)", "frequency (Hz)"),
            "click": {"model": model}}


def control_figure(inp: ReportInputs) -> dict | None:
    """Figure 18 (ours beside the thesis's printed digits) over the gain, with the per-axis
    critical gains of the ZOH hypothesis marked."""
    if inp.control is None:
        return None
    f18, thr = figure18_table(inp.control), threshold_table(inp.control)
    g = f18["gain_N_m"].tolist()
    # log axes: a printed 0 (the thesis's angle column) is a gap, its hover in the table
    data = [{"type": "scatter", "mode": "lines+markers", "name": name, "x": g,
             "y": [float(v) if v > 0 else None for v in f18[col]],
             "yaxis": axis, "marker": {"symbol": sym},
             "hovertemplate": f"{name}<br>K %{{x:.4g}} N·m: %{{y:.4g}}<extra></extra>"}
            for name, col, axis, sym in (("rate error, ours (rad/s)", "rate_rad_s", "y", "circle"),
                                         ("rate error, thesis (rad/s, one digit)", "thesis_rate_rad_s", "y", "x"),
                                         ("t2 pointing error, ours (rad)", "t2_pointing_rad", "y2", "circle"),
                                         ("angle error, thesis (rad, one digit)", "thesis_angle_rad", "y2", "x"))]
    zoh = thr.iloc[0]
    shapes = [{"type": "line", "xref": "x", "yref": "paper", "x0": float(zoh[f"K_crit_t{a}_N_m"]),
               "x1": float(zoh[f"K_crit_t{a}_N_m"]), "y0": 0, "y1": 1, "line": {"dash": "dash", "color": "red"}}
              for a in (1, 2, 3) if np.isfinite(zoh[f"K_crit_t{a}_N_m"])]
    annotations = [{"x": float(np.log10(s["x0"])), "y": 1.0, "yref": "paper", "xref": "x", "showarrow": False,
                    "text": f"K_crit,t{a} ({zoh['model']})", "textangle": -90, "xanchor": "right",
                    "yanchor": "top", "font": {"size": 9, "color": "red"}} for a, s in zip((1, 2, 3), shapes)]
    layout = _layout("Figure 18 rerun beside the thesis, and the stability thresholds", "PD gain K (N·m)",
                     "rate error (rad/s)", shapes=shapes, annotations=annotations,
                     xaxis={"type": "log", "title": {"text": "PD gain K (N·m)"}, "anchor": "y2"},
                     yaxis={"type": "log", "title": {"text": "rate error (rad/s)"}, "domain": [0.55, 1]},
                     yaxis2={"type": "log", "title": {"text": "angle error (rad)"}, "domain": [0, 0.45]})
    return {"data": data, "layout": layout}


# --- Markdown → HTML ------------------------------------------------------------------------

_INLINE = [(re.compile(r"`([^`]+)`"), r"<code>\1</code>"),
           (re.compile(r"\*\*(.+?)\*\*"), r"<strong>\1</strong>"),
           (re.compile(r"(?<![\w*])\*(?=\S)(.+?)(?<=\S)\*(?![\w*])"), r"<em>\1</em>")]


def _inline(text: str) -> str:
    out = html.escape(text, quote=False)
    for pattern, repl in _INLINE:
        out = pattern.sub(repl, out)
    return out


def _table(rows: list) -> str:
    cells = [[c.strip() for c in r.strip().strip("|").split("|")] for r in rows]
    head = "".join(f"<th>{_inline(c)}</th>" for c in cells[0])
    body = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in cells[2:])
    return f'<div class="table-wrap"><table class="sortable"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:60]


def markdown_html(text: str, figure) -> tuple:
    """(HTML, headings) of the report's Markdown (the subset report.md uses: #-headings,
    paragraphs, pipe tables, "- " lists, fenced code, images on their own line, `code`,
    **bold**, *italic*); ``figure(src, alt)`` returns the HTML put where an image was.
    headings: [(level, id, text)]."""
    out, headings, para, lines, i = [], [], [], text.split("\n"), 0

    def flush():
        if para:
            out.append(f"<p>{_inline(' '.join(para))}</p>")
            para.clear()
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            out.append(f"<pre>{html.escape(chr(10).join(lines[i + 1:j]))}</pre>")
            i = j + 1
            continue
        m = re.match(r"(#{1,3}) (.*)", line)
        image = re.fullmatch(r"!\[([^\]]*)\]\(([^)]+)\)", line.strip())
        if m:
            flush()
            level, title = len(m.group(1)), m.group(2)
            anchor = f"s-{len(headings)}-{_slug(title)}"
            headings.append((level, anchor, title))
            out.append(f'<h{level} id="{anchor}">{_inline(title)}</h{level}>')
        elif image:
            flush()
            out.append(figure(image.group(2), image.group(1)))
        elif line.startswith("|"):
            flush()
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            out.append(_table(lines[i:j]))
            i = j
            continue
        elif line.startswith("- "):
            flush()
            j = i
            while j < len(lines) and lines[j].startswith("- "):
                j += 1
            out.append("<ul>" + "".join(f"<li>{_inline(x[2:])}</li>" for x in lines[i:j]) + "</ul>")
            i = j
            continue
        elif not line.strip():
            flush()
        else:
            para.append(line)
        i += 1
    flush()
    return "\n".join(out), headings


# --- the page ------------------------------------------------------------------------------

def _script_text(text: str) -> str:
    """Text safe inside <script>: no "</script" can end it early."""
    return re.sub(r"</(script)", r"<\\/\1", text, flags=re.IGNORECASE)


def page_data(inp: ReportInputs) -> dict:
    """Everything the page's scripts draw, from the run's results (module docstring)."""
    meshes = {key: display_mesh(s) for key, s in inp.sets.items()}
    data = {"sets": {s.name: _mesh_data(s, meshes[key]) for key, s in inp.sets.items()},
            "frequency_scale": inp.cfg.frequency_scale, "assembled": {}}
    for m in inp.models:
        a = _assembled_data(inp, m, {b: meshes[(b, m)] for b in BODIES})
        if a is not None:
            data["assembled"][m] = a
    shape_model = next(m for m in ("solid", "shell", "beam") if m in inp.models)
    data["cantilever_default"] = inp.sets[("transmitter", shape_model)].name
    return data


def write(report_dir: Path, inputs: ReportInputs) -> Path:
    """Write ``index.html`` into ``report_dir`` from its ``report.md`` (written first, by
    :func:`brm.report.report.write`) and ``inputs``; returns its path."""
    d = Path(report_dir)
    data = page_data(inputs)
    figures = {}
    builders = {"coupling_bars.png": lambda: coupling_figure(inputs),
                **{f"freefree_{m}.png": (lambda m=m: freefree_figure(inputs, m)) for m in inputs.freefree}}
    assembled_placed = []

    def figure(src: str, alt: str) -> str:
        fid = f"fig-{len(figures) + 1}"
        if src.startswith("mode_shapes"):
            figures[fid] = {"viewer": "cantilever"}
            return (f'<figure class="brm-figure" data-source="{src}" id="{fid}">'
                    + _cantilever_html() + f"<figcaption>{html.escape(alt)}: the cantilever mode viewer "
                    "(report.md shows the first six modes of this set as a PNG)</figcaption></figure>")
        figures[fid] = builders[src]()
        out = (f'<figure class="brm-figure" data-source="{src}" id="{fid}"><div class="plot" id="{fid}-plot">'
               f"</div><figcaption>{html.escape(alt)} (interactive; report.md: {src})</figcaption></figure>")
        if src.startswith("freefree_") and data["assembled"] and not assembled_placed:
            assembled_placed.append(True)
            out += _assembled_html()
        return out

    body, headings = markdown_html((d / "report.md").read_text(), figure)
    if not assembled_placed and data["assembled"]:  # no viewer without a full model's shapes (truth not run)
        body += _assembled_html()
    control = control_figure(inputs)
    if control is not None:
        figures["fig-control"] = control
        anchor = next((a for _, a, t in headings if "Control" in t), None)
        block = ('<figure class="brm-figure" data-source="page" id="fig-control"><div class="plot" '
                 'id="fig-control-plot"></div><figcaption>Figure 18 and the thresholds, drawn from '
                 '<code>csi_figure18.csv</code> and <code>csi_thresholds.csv</code> (page only; report.md has the '
                 "tables). This run keeps no time histories of the engagement (the control study stores figures "
                 "of merit only), so none are drawn.</figcaption></figure>")
        body = _after_section_intro(body, anchor, block)
    toc = "".join(f'<li class="l{lv}"><a href="#{a}">{_inline(t)}</a></li>' for lv, a, t in headings if lv > 1)
    notes = ("Self-contained page: every script and number is inside this file, it makes no network request. "
             "Tables sort on a click on their heading. Figures are drawn from the run's own results; hover shows "
             "each value (and its stated error where the run states one), a click on a legend entry toggles it. "
             "Shapes are decimated for display: " + "; ".join(sorted({s['note'] for s in data['sets'].values()}))
             + ". Modes have unit modal mass, not a physical amplitude: the amplitude slider sets the largest "
             "displacement drawn as a fraction of the body's length; colour is |u| over its largest value.")
    payload = json.dumps({**data, "figures": _json_safe(figures)}, allow_nan=False)
    css = (ASSETS / "page.css").read_text()
    js = (ASSETS / "page.js").read_text()
    doc = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
           "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
           f"<title>{html.escape(headings[0][2] if headings else 'BRM report')}</title><style>{css}</style></head>"
           f"<body><nav id=\"toc\"><ul>{toc}</ul></nav><main>"
           f"<p class=\"page-note\">{html.escape(notes)}</p>{body}</main>"
           f"<script type=\"application/json\" id=\"brm-data\">{_script_text(payload)}"
           f"</script><script type=\"text/plain\" id=\"brm-plotly\">{_script_text(get_plotlyjs())}</script>"
           f"<script type=\"text/plain\" id=\"brm-page\">{_script_text(js)}</script><script>{BOOT}</script>"
           "</body></html>\n")
    path = d / PAGE
    path.write_text(doc, encoding="utf-8")
    return path


def _after_section_intro(body: str, anchor, block: str) -> str:
    """``block`` placed before the first table of the section headed ``anchor`` (at the end when
    there is none)."""
    if anchor is None:
        return body + block
    start = body.index(f'id="{anchor}"')
    at = body.find('<div class="table-wrap">', start)
    return body + block if at < 0 else body[:at] + block + body[at:]


def _cantilever_html() -> str:
    return ('<div class="brm-viewer" id="cantilever-viewer"><div class="controls">'
            '<label>body <select id="cv-body"></select></label> <label>model <select id="cv-model"></select>'
            '</label> <label>mode <select id="cv-mode"></select></label> <label>amplitude <input id="cv-amp" '
            'type="range" min="0" max="0.3" step="0.005" value="0.1"></label> <button id="cv-play">pause</button>'
            '</div><div class="info" id="cv-info"></div><div class="plot3d" id="cv-plot"></div>'
            '<div class="note" id="cv-note"></div></div>')


def _assembled_html() -> str:
    return ('<figure class="brm-figure brm-viewer-figure" data-source="page" id="fig-assembled">'
            '<div class="brm-viewer" id="assembled-viewer"><div class="controls">'
            '<label>model <select id="av-model"></select></label> <label>α <input id="av-alpha" type="range" '
            'min="0" max="0" step="1" value="0"> <span id="av-alpha-text"></span></label> '
            '<label>root <select id="av-root"></select></label> <label>amplitude <input id="av-amp" type="range" '
            'min="0" max="0.3" step="0.005" value="0.1"></label> <label><input id="av-full" type="checkbox" '
            'disabled> full FE model</label> <button id="av-play">pause</button></div>'
            '<div class="info" id="av-info"></div><div class="plot3d" id="av-plot"></div></div>'
            "<figcaption>The assembled spacecraft: each converged free-free root (section 6) expanded onto both "
            "meshes by Eq 12, 15–18 (rigid motion at B* through T(α) and each body's Φ_R, plus its Φ_E q), both "
            "telescopes placed by the layout (receiver turned by α about t1 through B*); at the full FE model's "
            "angles the toggle shows that model's own mode and the MAC of the pair (for an exact degenerate pair, "
            "the pair's plane oriented as in the convergence study's synthesis). Page only.</figcaption></figure>")
