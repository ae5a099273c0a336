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

# What a command's worker processes import before their first job: their server is started, and
# imports it, before the command's own module is imported here (the two imports run side by side).
WORKER_IMPORTS = {"run": ("brm.pipeline",)}


def start_workers(command: str) -> None:
    """Start the worker server of ``command`` (WORKER_IMPORTS) if it has workers: first thing,
    before the command's imports (brm_kernel.process.worker_context)."""
    if command in WORKER_IMPORTS:
        from brm_kernel.process import worker_context

        worker_context(WORKER_IMPORTS[command])


__all__ = ["COMMANDS", "WORKER_IMPORTS", "start_workers"]
