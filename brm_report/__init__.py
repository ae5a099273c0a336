"""The main job's configuration, comparison tables, plots and report (used by pipeline.py).

Reads modal sets (modal_data) and dynamics results (brm_dyn); never imports fem — the
pipeline hands it what the FE stage produced.
"""
