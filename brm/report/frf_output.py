"""The frequency-response files of ``python -m brm frf`` (brm_dyn.control.frf computes them).

``frf_plant.csv``: one row per frequency: ``omega_rad_s``, ``frequency_hz``, then for each
torque axis j and response r the magnitude and phase (deg) of r/u_j: ``theta_<axis>_per_u_<axis>``
(rad/(N·m)) for the three pointing-error axes and ``<mode>_per_u_<axis>`` (kg^½·m/(N·m)) for each
modal coordinate (columns ``…_mag`` and ``…_phase_deg``; u the torque on the spacecraft, the
wheels' −ḣ_W). ``frf_interface_<body>.csv`` (FE sets only): the apparent mass M_app(jω) at A,
``M_<row>_<col>_mag``/``_phase_deg`` for rows and columns tx..rz (kg, kg·m, kg·m²). Floats are
repr-exact (``%.17g``). ``frf.png``: the Bode plot of θ_i/u_i per axis, and |M_app| diagonal per
body. The first line of each CSV is a ``#`` comment stating the model, α and ζ.
"""

import io

import numpy as np

from brm_dyn.control.linear import AXES
from modal_data.modal_set import DOF_NAMES


def _csv(header: str, columns: dict) -> bytes:
    buf = io.StringIO()
    buf.write(f"# {header}\n" + ",".join(columns) + "\n")
    np.savetxt(buf, np.column_stack(list(columns.values())), delimiter=",", fmt="%.17g")
    return buf.getvalue().encode()


def _mag_phase(name: str, h) -> dict:
    return {f"{name}_mag": np.abs(h), f"{name}_phase_deg": np.degrees(np.angle(h))}


def plant_csv(response, header: str) -> bytes:
    """``frf_plant.csv`` of a :class:`brm_dyn.control.frf.PlantResponse` (module doc)."""
    w = response.omega_rad_s
    cols = {"omega_rad_s": w, "frequency_hz": w / (2.0 * np.pi)}
    for j, u in enumerate(AXES):
        for i, a in enumerate(AXES):
            cols.update(_mag_phase(f"theta_{a}_per_u_{u}", response.theta[:, i, j]))
        for k, m in enumerate(response.modes):
            cols.update(_mag_phase(f"{m}_per_u_{u}", response.eta[:, k, j]))
    return _csv(header, cols)


def interface_csv(omega_rad_s, m_app, header: str) -> bytes:
    """``frf_interface_<body>.csv`` of an apparent mass (n_ω, 6, 6) (module doc)."""
    cols = {"omega_rad_s": omega_rad_s, "frequency_hz": omega_rad_s / (2.0 * np.pi)}
    for i, r in enumerate(DOF_NAMES):
        for j, c in enumerate(DOF_NAMES):
            cols.update(_mag_phase(f"M_{r}_{c}", m_app[:, i, j]))
    return _csv(header, cols)


def plot_frf(path, response, interface: dict, title: str) -> None:
    """``frf.png``: |θ_i/u_i| and its phase per axis; |M_app| diagonal per body if any."""
    from matplotlib.figure import Figure

    rows = 3 if interface else 2
    fig = Figure(figsize=(8, 3 * rows))
    axes = fig.subplots(rows, 1, sharex=True)
    w = response.omega_rad_s
    for i, a in enumerate(AXES):
        h = response.theta[:, i, i]
        axes[0].loglog(w, np.abs(h), label=f"θ_{a}/u_{a}")
        axes[1].semilogx(w, np.degrees(np.unwrap(np.angle(h))), label=f"θ_{a}/u_{a}")
    axes[0].set_ylabel("|θ/u| (rad/(N·m))")
    axes[1].set_ylabel("phase (deg)")
    for body, m_app in interface.items():
        for i, d in enumerate(DOF_NAMES):
            axes[2].loglog(w, np.abs(m_app[:, i, i]), label=f"{body} {d}")
        axes[2].set_ylabel("|apparent mass at A|")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("ω (rad/s)")
    axes[0].set_title(title)
    fig.savefig(path, dpi=110, format="png")
