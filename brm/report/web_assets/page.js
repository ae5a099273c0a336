// The report page's scripts (brm/report/web.py writes them inline): sortable tables, the
// plotly figures, the cantilever and the assembled-spacecraft mode viewers. All data come from
// the JSON block #brm-data; node arrays are base64 float32 (points, shapes) or uint32 (triangles).
(function () {
  "use strict";
  const DATA = JSON.parse(document.getElementById("brm-data").textContent);
  const PERIOD_S = 1.6;  // animation period of a mode (s)
  const FRAME_MS = 80;

  // fn() once el first comes near the screen: figures and viewers render lazily
  function whenVisible(el, fn) {
    const obs = new IntersectionObserver(entries => {
      if (entries.some(e => e.isIntersecting)) { obs.disconnect(); fn(); }
    }, {rootMargin: "300px"});
    obs.observe(el);
  }

  function decode(s, Type) {
    const bin = atob(s);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Type(bytes.buffer);
  }

  const meshCache = {};
  function mesh(key) {
    if (!meshCache[key]) {
      const s = DATA.sets[key];
      meshCache[key] = Object.assign({}, s, {
        points: decode(s.points, Float32Array), triangles: decode(s.triangles, Uint32Array),
        phiE: decode(s.phi_E, Float32Array), phiR: decode(s.phi_R, Float32Array)});
    }
    return meshCache[key];
  }

  // ---- sortable tables ----
  function cellValue(td) {
    const t = td.textContent.trim();
    const v = Number(t.replace(/^\+/, ""));
    return t !== "" && !Number.isNaN(v) ? v : null;
  }
  document.querySelectorAll("table.sortable").forEach(function (table) {
    table.querySelectorAll("th").forEach(function (th, col) {
      th.addEventListener("click", function () {
        const body = table.tBodies[0];
        const rows = Array.from(body.rows);
        const asc = th.dataset.sort !== "asc";
        table.querySelectorAll("th").forEach(h => { delete h.dataset.sort; });
        th.dataset.sort = asc ? "asc" : "desc";
        const numeric = rows.every(r => r.cells[col].textContent.trim() === "" || cellValue(r.cells[col]) !== null);
        rows.sort(function (a, b) {
          let d;
          if (numeric) {
            const x = cellValue(a.cells[col]), y = cellValue(b.cells[col]);
            d = (x === null ? Infinity : x) - (y === null ? Infinity : y);
          } else {
            d = a.cells[col].textContent.localeCompare(b.cells[col].textContent);
          }
          return asc ? d : -d;
        });
        rows.forEach(r => body.appendChild(r));
      });
    });
  });

  // ---- 3D drawing shared by both viewers ----
  const SCENE = {aspectmode: "data", xaxis: {title: {text: "t1 (m)"}}, yaxis: {title: {text: "t2 (m)"}},
                 zaxis: {title: {text: "t3 (m)"}}, camera: {eye: {x: 1.6, y: -1.6, z: 0.9}}};

  function meshTrace(m, name, showscale) {
    const n = m.triangles.length / 3, i = new Array(n), j = new Array(n), k = new Array(n);
    for (let t = 0; t < n; t++) { i[t] = m.triangles[3 * t]; j[t] = m.triangles[3 * t + 1]; k[t] = m.triangles[3 * t + 2]; }
    return {type: "mesh3d", name: name, showlegend: true, i: i, j: j, k: k, colorscale: "Viridis", cmin: 0, cmax: 1,
            flatshading: true, showscale: showscale, colorbar: {title: {text: "|u| / max"}, len: 0.6},
            hovertemplate: name + "<br>|u|/max %{intensity:.3f}<extra></extra>"};
  }

  // positions (flat x, y, z) of a mesh's points displaced by s·u, placed by (R, t)
  function placed(m, u, s, R, t) {
    const n = m.n_points, x = new Array(n), y = new Array(n), z = new Array(n), p = m.points;
    for (let a = 0; a < n; a++) {
      const px = p[3 * a] + s * u[3 * a], py = p[3 * a + 1] + s * u[3 * a + 1], pz = p[3 * a + 2] + s * u[3 * a + 2];
      if (R) {
        x[a] = R[0] * px + R[1] * py + R[2] * pz + t[0];
        y[a] = R[3] * px + R[4] * py + R[5] * pz + t[1];
        z[a] = R[6] * px + R[7] * py + R[8] * pz + t[2];
      } else { x[a] = px; y[a] = py; z[a] = pz; }
    }
    return [x, y, z];
  }
  function magnitude(u) {
    const n = u.length / 3, out = new Array(n);
    for (let a = 0; a < n; a++) out[a] = Math.hypot(u[3 * a], u[3 * a + 1], u[3 * a + 2]);
    return out;
  }
  function pick(xyz, idx) { return xyz.map(c => idx.map(i => c[i])); }

  // One frame at a time, FRAME_MS after the last one was drawn, only while the viewer is on
  // screen and the page has loaded (software WebGL redraws are slow; the page stays responsive).
  function Animator(div, update) {
    this.playing = true;
    this.frames = 0;
    let visible = false;
    new IntersectionObserver(entries => { visible = entries[entries.length - 1].isIntersecting; }).observe(div);
    const t0 = performance.now();
    const step = () => {
      if (!this.playing || !visible || !div.data || document.readyState !== "complete") {
        setTimeout(step, 200);
        return;
      }
      const phase = Math.cos(2 * Math.PI * ((performance.now() - t0) / 1000) / PERIOD_S);
      Promise.resolve(update(phase)).finally(() => { this.frames++; setTimeout(step, FRAME_MS); });
    };
    setTimeout(step, 200);
  }
  function playButton(button, anim) {
    button.addEventListener("click", () => {
      anim.playing = !anim.playing;
      button.textContent = anim.playing ? "pause" : "play";
    });
  }
  function fill(select, items, value) {
    select.innerHTML = "";
    items.forEach(([v, text]) => { const o = document.createElement("option"); o.value = v; o.textContent = text; select.appendChild(o); });
    if (value !== undefined) select.value = value;
  }

  // ---- cantilever viewer ----
  function cantileverViewer() {
    const root = document.getElementById("cantilever-viewer");
    if (!root) return null;
    const div = document.getElementById("cv-plot");
    const el = id => document.getElementById(id);
    const keys = Object.keys(DATA.sets);
    const first = DATA.sets[DATA.cantilever_default];
    const state = {body: first.body, model: first.model, mode: 0, shape: null, scale: 0, key: first.key};
    const bodies = [...new Set(keys.map(k => DATA.sets[k].body))];
    const models = [...new Set(keys.map(k => DATA.sets[k].model))];
    fill(el("cv-body"), bodies.map(b => [b, b]), state.body);
    fill(el("cv-model"), models.map(m => [m, m]), state.model);

    function modeList() {
      const s = DATA.sets[state.key];
      fill(el("cv-mode"), s.frequencies_hz.map((f, k) => [k, `${k + 1}: ${f.toFixed(3)} Hz, ${s.mode_types[k]}`]), state.mode);
    }
    function shape() {
      const m = mesh(state.key), P = m.n_points, k = state.mode;
      const u = m.phiE.subarray(3 * P * k, 3 * P * (k + 1));
      const mag = magnitude(u), umax = Math.max(...mag) || 1;
      state.shape = u;
      state.magnitude = mag.map(v => v / umax);
      state.scale = Number(el("cv-amp").value) * m.length_m / umax;
    }
    function traces(phase) {
      const m = mesh(state.key), xyz = placed(m, state.shape, phase * state.scale, null, null);
      const clamp = pick(xyz, m.clamped);
      const out = [Object.assign(meshTrace(m, m.key, true), {x: xyz[0], y: xyz[1], z: xyz[2], intensity: state.magnitude}),
                   {type: "scatter3d", mode: "markers", name: "clamped (attachment region)", x: clamp[0], y: clamp[1], z: clamp[2],
                    marker: {size: 2.5, color: "#c00"}, hoverinfo: "name"}];
      if (m.centreline) {
        const c = pick(xyz, m.centreline);
        out.push({type: "scatter3d", mode: "lines", name: "centreline", x: c[0], y: c[1], z: c[2], line: {color: "#333", width: 4}});
      }
      return out;
    }
    function info() {
      const s = DATA.sets[state.key], k = state.mode;
      const share = s.mass_share ? s.mass_share[k].map((v, i) => `${["tx", "ty", "tz", "rx", "ry", "rz"][i]} ${(100 * v).toFixed(2)} %`).join(", ") : "n/a";
      el("cv-info").innerHTML = `<b>${s.key}</b>, mode ${k + 1}: <b>${s.frequencies_hz[k].toFixed(4)} Hz</b> (FE, unscaled), type <b>${s.mode_types[k]}</b>; effective-mass share about A: ${share}`;
      el("cv-note").textContent = "Drawn: " + s.note + "; clamped nodes in red.";
    }
    function draw() {
      shape(); info();
      return Plotly.react(div, traces(1), {scene: SCENE, margin: {l: 0, r: 0, t: 10, b: 0}, uirevision: "keep",
                                           legend: {x: 0, y: 1}, height: 520});
    }
    function select() {
      const key = `${el("cv-body").value}.${el("cv-model").value}`;
      if (DATA.sets[key]) { state.key = key; }
      if (state.mode >= DATA.sets[state.key].n_modes) state.mode = 0;
      modeList(); draw();
    }
    el("cv-body").addEventListener("change", select);
    el("cv-model").addEventListener("change", select);
    el("cv-mode").addEventListener("change", () => { state.mode = Number(el("cv-mode").value); draw(); });
    el("cv-amp").addEventListener("input", () => { shape(); });
    const anim = new Animator(div, phase => {
      const m = mesh(state.key), xyz = placed(m, state.shape, phase * state.scale, null, null);
      const c = pick(xyz, m.clamped);
      const xs = [xyz[0], c[0]], ys = [xyz[1], c[1]], zs = [xyz[2], c[2]], idx = [0, 1];
      if (m.centreline) { const l = pick(xyz, m.centreline); xs.push(l[0]); ys.push(l[1]); zs.push(l[2]); idx.push(2); }
      return Plotly.restyle(div, {x: xs, y: ys, z: zs}, idx);
    });
    playButton(el("cv-play"), anim);
    modeList();
    whenVisible(root, draw);
    return {state: state, animator: anim, select: select, draw: draw};
  }

  // ---- assembled-spacecraft viewer ----
  function assembledViewer() {
    const root = document.getElementById("assembled-viewer");
    if (!root) return null;
    let shown = false;
    const el = id => document.getElementById(id);
    const div = el("av-plot");
    const models = Object.keys(DATA.assembled);
    const state = {model: models[0], alpha: 0, root: 0, full: false, shapes: null, scale: 0};
    const decoded = {};
    function A() {
      const a = DATA.assembled[state.model];
      if (!decoded[state.model]) decoded[state.model] = {coeff: decode(a.coefficients, Float32Array), placement: decode(a.placement, Float32Array)};
      return Object.assign({}, a, decoded[state.model]);
    }
    fill(el("av-model"), models.map(m => [m, m]), state.model);

    function roots() {
      const a = A(), i = state.alpha;
      fill(el("av-root"), a.roots.map((r, q) => [q, `root ${r}: ${a.frequencies_hz[i][q].toFixed(3)} Hz, ${a.labels[i][q]}`]), state.root);
    }
    // Eq 12 on the drawn points: Φ_R U_A + Φ_E q with the (q, U_A) computed by brm_dyn.freefree.expansion
    function bodyShape(a, b) {
      const m = mesh(a.sets[b]), P = 3 * m.n_points, n = a.n_modes[b], stride = a.stride;
      const base = ((state.alpha * a.roots.length + state.root) * 2 + b) * stride;
      const u = new Float64Array(P);
      for (let k = 0; k < n; k++) {
        const c = a.coeff[base + k];
        if (c !== 0) for (let p = 0; p < P; p++) u[p] += c * m.phiE[k * P + p];
      }
      for (let j = 0; j < 6; j++) {
        const c = a.coeff[base + stride - 6 + j];
        if (c !== 0) for (let p = 0; p < P; p++) u[p] += c * m.phiR[j * P + p];
      }
      return u;
    }
    function fullAvailable(a) { return a.full[String(state.alpha)] !== undefined; }
    function shapes() {
      const a = A();
      const full = state.full && fullAvailable(a);
      state.shapes = [0, 1].map(b => full ? decode(a.full[String(state.alpha)][state.root].shape[b], Float32Array) : bodyShape(a, b));
      const mags = state.shapes.map(magnitude);
      const umax = Math.max(...mags.map(v => Math.max(...v))) || 1;
      state.magnitude = mags.map(v => v.map(x => x / umax));
      const L = Math.max(...a.sets.map(k => DATA.sets[k].length_m));
      state.scale = Number(el("av-amp").value) * L / umax;
    }
    function placement(a, b) {
      const o = (state.alpha * 2 + b) * 12;
      return [a.placement.subarray(o, o + 9), a.placement.subarray(o + 9, o + 12)];
    }
    function positions(phase) {
      const a = A();
      return [0, 1].map(b => { const [R, t] = placement(a, b); return placed(mesh(a.sets[b]), state.shapes[b], phase * state.scale, R, t); });
    }
    function traces(phase) {
      const a = A(), xyz = positions(phase), out = [];
      [0, 1].forEach(b => {
        const m = mesh(a.sets[b]);
        out.push(Object.assign(meshTrace(m, m.key, b === 0), {x: xyz[b][0], y: xyz[b][1], z: xyz[b][2], intensity: state.magnitude[b]}));
      });
      [0, 1].forEach(b => {
        const c = pick(xyz[b], mesh(a.sets[b]).clamped);
        out.push({type: "scatter3d", mode: "markers", name: `attachment region, ${a.sets[b]}`, x: c[0], y: c[1], z: c[2],
                  marker: {size: 2.5, color: "#c00"}, hoverinfo: "name"});
      });
      out.push({type: "scatter3d", mode: "markers", name: "B*", x: [0], y: [0], z: [0], marker: {size: 5, color: "black", symbol: "diamond"}});
      return out;
    }
    function info() {
      const a = A(), i = state.alpha, q = state.root;
      el("av-alpha-text").textContent = `${a.alpha_deg[i].toFixed(2)}°`;
      const full = fullAvailable(a);
      el("av-full").disabled = !full;
      if (!full) el("av-full").checked = false;
      state.full = el("av-full").checked;
      let text = `<b>${state.model}</b>, α = ${a.alpha_deg[i].toFixed(2)}°, root ${a.roots[q]} (${a.labels[i][q]}): ` +
                 `<b>${a.frequencies_hz[i][q].toFixed(4)} Hz</b> (× S = ${DATA.frequency_scale}), stated error ${a.stated_error_pct[i][q].toPrecision(2)} %. `;
      if (full) {
        const f = a.full[String(i)][q];
        text += `Full FE model at this angle: root ${f.full_root}, ${f.full_hz.toFixed(4)} Hz, MAC with the synthesis <b>${f.mac.toFixed(4)}</b>` +
                (state.full ? " — showing the full model's own shape." : " — tick 'full FE model' to see its own shape.");
      } else {
        text += a.truth_angles_deg.length ? `The full FE model ran at α = ${a.truth_angles_deg.join(", ")}° (the toggle is live there).`
                                          : "No full FE model ran for this model (its convergence is the n vs 2n estimate only).";
      }
      el("av-info").innerHTML = text;
    }
    function draw() {
      info(); shapes();
      return Plotly.react(div, traces(1), {scene: Object.assign({}, SCENE, {xaxis: {title: {text: "B1 (m)"}}, yaxis: {title: {text: "B2 (m)"}}, zaxis: {title: {text: "B3 (m)"}}}),
                                           margin: {l: 0, r: 0, t: 10, b: 0}, uirevision: "keep", legend: {x: 0, y: 1}, height: 560});
    }
    function setModel() {
      state.model = el("av-model").value;
      const a = A();
      el("av-alpha").max = a.alpha_deg.length - 1;
      state.alpha = Math.min(state.alpha, a.alpha_deg.length - 1);
      el("av-alpha").value = state.alpha;
      state.root = Math.min(state.root, a.roots.length - 1);
      roots();
      if (shown) draw();
    }
    el("av-model").addEventListener("change", setModel);
    el("av-alpha").addEventListener("input", () => { state.alpha = Number(el("av-alpha").value); roots(); draw(); });
    el("av-root").addEventListener("change", () => { state.root = Number(el("av-root").value); draw(); });
    el("av-amp").addEventListener("input", () => { shapes(); });
    el("av-full").addEventListener("change", () => { draw(); });
    const anim = new Animator(div, phase => {
      const xyz = positions(phase), a = A();
      const c = [0, 1].map(b => pick(xyz[b], mesh(a.sets[b]).clamped));
      return Plotly.restyle(div, {x: [xyz[0][0], xyz[1][0], c[0][0], c[1][0]], y: [xyz[0][1], xyz[1][1], c[0][1], c[1][1]],
                                  z: [xyz[0][2], xyz[1][2], c[0][2], c[1][2]]}, [0, 1, 2, 3]);
    });
    playButton(el("av-play"), anim);
    function open(model, alphaIndex, rootNumber) {
      const a = DATA.assembled[model];
      const q = a ? a.roots.indexOf(rootNumber) : -1;
      if (q < 0) return false;
      el("av-model").value = model; state.model = model;
      state.alpha = alphaIndex; state.root = q;
      setModel();
      root.scrollIntoView({behavior: "instant", block: "center"});
      return true;
    }
    setModel();
    whenVisible(root, () => { shown = true; draw(); });
    return {state: state, animator: anim, open: open, draw: draw};
  }

  // ---- figures ----
  const viewers = {cantilever: cantileverViewer(), assembled: assembledViewer()};
  Object.entries(DATA.figures).forEach(([id, spec]) => {
    if (spec.viewer) return;
    const div = document.getElementById(id + "-plot");
    whenVisible(div, () => {
      Plotly.newPlot(div, spec.data, Object.assign({height: 480}, spec.layout), {responsive: true, displaylogo: false});
      if (spec.click && viewers.assembled) {
        div.on("plotly_click", ev => {
          const p = ev.points[0];
          if (!p || !p.customdata) return;
          if (!viewers.assembled.open(spec.click.model, p.customdata[1], p.customdata[0])) {
            document.getElementById("av-info").textContent = `root ${p.customdata[0]} at that angle is not in the converged band: not shown.`;
          }
        });
      }
    });
  });
  window.brmPage = {viewers: viewers, data: DATA};
})();
