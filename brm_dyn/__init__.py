"""The two-body BRM spacecraft: inertia, Eq 14–18 transforms, free-free eigenvalues (Eq 24–25),
simulation and control (Eq 1–10, 19–23).

Modules (SI units throughout; frames {B} = t frame at B*, ρ = t rotated by α about t1):
- ``layout``: body placements relative to B* (``data/default_layout.toml``, ``load_layout``);
- ``inertia``: rigid bodies from M_AR, II.B.1 I_τ, I_ρ(α), I_S(α);
- ``transforms``: Eq 15–18 T_τ, T_ρ(α), M_AEO = M_AE T, M_ARO = Tᵀ M_AR T (``transform_to_body``);
- ``freefree``: Eq 24 assembly and the batched Eq 25 solver (``free_free_eigen``);
- ``thesis_case``: Figure 17 from the thesis inputs; ``fe_case``: the same for FE modal sets;
- ``coupling``: FE M_AEO beside Figure 14 and the bound Σ M_AEOᵀM_AEO ≤ M_ARO;
- ``errors``: BrmDynError and subclasses (input), IntegrationError and SimulationTimeout (run time);
- ``control``: Eq 8 PD law, Eq 19 second-order filters (lead/lag, notch, NMP notch), Eq 20–21,
  Eq 5 feedforward and the ``Controller`` (continuous or sampled, with a loop delay), which is
  one LTI block on the attitude error (``ControlBlock``) built by a law registered by name
  (``register_law``);
- ``quaternion``: scalar-last quaternions and attitude-error angles robust at nanoradians;
- ``plant``: the two flexible bodies about B* (``thesis_plant``, ``thesis_preset_plant``, ``fe_plant``);
- ``scenario``: the Eq 10 command and Eq 9 initial state (``THESIS_INITIAL``: 10 nrad);
- ``state``: the named slots of the simulation state; ``dynamics``: its right-hand side
  (Eq 1–10 with the Eq 22–23 flexibility torque, numba-compiled);
- ``simulation``: ``simulate`` → ``SimulationResult`` (time histories, figures of merit);
- ``linear``: the linear closed loop (A, B, C, D with names; continuous or ZOH), critical gains,
  loop crossings, python-control and .mat export;
- ``thesis_control``: Figure 18 and the instability gains beside ours, the sample-period hypothesis;
- ``sweep``: Figures 18–20 style sweeps, frozen ``Case`` lists → a pandas table over any
  ``concurrent.futures`` executor (``run_sweep``; a process pool or Dask); ``sweep_cases`` the
  built-in lists with the printed rows, ``sweep_output`` their CSV and plots (imported on use:
  pandas and tqdm stay out of ``import brm_dyn``).
This package reads modal sets (``modal_data``) only; it never imports ``fem``. The public API
is :data:`__all__` (re-exported here).
The names are loaded on first use (PEP 562 ``__getattr__``): ``import brm_dyn`` or a submodule
(``brm_dyn.simulation.engagement``) does not import every other part, so a command pays only for
what it runs.
"""

from brm_kernel.lazy import lazy_exports

# public name -> the module that defines it
_HOMES = {
    "Controller": "brm_dyn.control.laws",
    "CouplingComparison": "brm_dyn.freefree.coupling", "compare_coupling": "brm_dyn.freefree.coupling",
    "BrmDynError": "brm_dyn.errors", "IntegrationError": "brm_dyn.errors", "SimulationTimeout": "brm_dyn.errors",
    "fe_free_free": "brm_dyn.freefree.fe_case",
    "FreeFreeResult": "brm_dyn.freefree.eigen", "default_alpha_grid": "brm_dyn.freefree.eigen",
    "free_free_eigen": "brm_dyn.freefree.eigen",
    "RigidBody": "brm_dyn.spacecraft.inertia", "SpacecraftInertia": "brm_dyn.spacecraft.inertia",
    "rigid_body_from_mass_matrix": "brm_dyn.spacecraft.inertia", "spacecraft_inertia": "brm_dyn.spacecraft.inertia",
    "Layout": "brm_dyn.spacecraft.layout", "load_layout": "brm_dyn.spacecraft.layout",
    "LinearModel": "brm_dyn.control.linear", "closed_loop": "brm_dyn.control.linear",
    "critical_gains": "brm_dyn.control.linear", "plant_model": "brm_dyn.control.linear",
    "Plant": "brm_dyn.plant", "fe_plant": "brm_dyn.plant", "thesis_plant": "brm_dyn.plant",
    "thesis_preset_plant": "brm_dyn.plant",
    "SimulationResult": "brm_dyn.simulation.engagement", "simulate": "brm_dyn.simulation.engagement",
    "thesis_free_free": "brm_dyn.freefree.thesis_case", "thesis_sensitivity": "brm_dyn.freefree.thesis_case",
    "transform_to_body": "brm_dyn.spacecraft.transforms",
}
__all__ = sorted(_HOMES)

__getattr__, __dir__ = lazy_exports(__name__, globals(), _HOMES)
