"""The project's commands, one module each (``add_arguments(parser)``, ``main(args) -> exit code``),
registered in :data:`COMMANDS` as ``name -> (module, one-line help)``. ``python -m brm NAME``
imports only the module of the command it runs, so a small command does not pay for the others'
imports. A new command is a module here plus one entry below (README documents each)."""

COMMANDS = {
    "run": ("brm.cli.run", "the main job: cantilever modes, modal files, free-free over α, studies, report"),
    "freefree": ("brm.cli.freefree", "free-free roots over α from two modal files (Eq 24–25)"),
    "simulate": ("brm.cli.simulate", "one 20 s engagement and the linear closed loop (Eq 1–10, 19–23)"),
    "sweep": ("brm.cli.sweep", "thesis Figures 18–20 rerun on a process pool or a Dask cluster"),
    "frf": ("brm.cli.frf", "frequency responses of the damped models: torque to pointing error and modes, interface force"),
    "export": ("brm.cli.export", "a modal set in the exchange formats of modal_data.formats (OP4, DMIG, …)"),
    "uq": ("brm.cli.uq", "uncertainty and Sobol sensitivity of the free-free roots and critical gains"),
}

__all__ = ["COMMANDS"]
