"""brm, the application: the commands (``brm.cli``, ``python -m brm``), the main job
(``brm.pipeline``), the studies built on the libraries (``brm.studies``: attachment fit, free-free
truth, thesis control study) and the report with every plot and report file (``brm.report``).
It may import every package below it (fem, brm_dyn, modal_data, brm_kernel); none imports it.
docs/ARCHITECTURE.md draws the house."""

__all__: list = []
