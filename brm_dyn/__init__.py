"""The two-body BRM spacecraft: inertia, Eq 14–18 transforms, free-free eigenvalues (Eq 24–25),
simulation and control (Eq 1–10, 19–23).

Modules (SI units throughout; frames {B} = t frame at B*, ρ = t rotated by α about t1):
- ``layout``: body placements relative to B* (``data/default_layout.toml``, ``load_layout``);
- ``inertia``: rigid bodies from M_AR, II.B.1 I_τ, I_ρ(α), I_S(α);
- ``transforms``: Eq 15–18 T_τ, T_ρ(α), M_AEO = M_AE T, M_ARO = Tᵀ M_AR T (``transform_to_body``);
- ``freefree``: Eq 24 assembly and the batched Eq 25 solver (``free_free_eigen``);
- ``thesis_case``: Figure 17 from the thesis inputs; ``fe_case``: the same for FE modal sets;
- ``coupling``: FE M_AEO beside Figure 14 and the bound Σ M_AEOᵀM_AEO ≤ M_ARO;
- ``errors``: BrmDynError and subclasses;
- ``control``: Eq 8 PD law, Eq 19 second-order filters (lead/lag, notch, NMP notch), Eq 20–21,
  Eq 5 feedforward and the ``Controller`` (continuous or sampled, with a loop delay);
- ``quaternion``: scalar-last quaternions and attitude-error angles robust at nanoradians;
- ``plant``: the two flexible bodies about B* (``thesis_plant``, ``thesis_preset_plant``, ``fe_plant``);
- ``scenario``: the Eq 10 command and Eq 9 initial state (``THESIS_INITIAL``: 10 nrad);
- ``state``: the named slots of the simulation state; ``dynamics``: its right-hand side
  (Eq 1–10 with the Eq 22–23 flexibility torque, numba-compiled);
- ``simulation``: ``simulate`` → ``SimulationResult`` (time histories, figures of merit).
This package reads modal sets (``modal_data``) only; it never imports ``fem``.
"""
