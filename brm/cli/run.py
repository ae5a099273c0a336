"""``python -m brm run`` (also ``python pipeline.py``), the main job: the telescopes' cantilever
modes → modal sets → comparisons with the thesis (Figures 12–14, 17) → free-free eigenvalues over
the gimbal angle α → the studies → report (the stages: brm.pipeline.STAGES).

    python -m brm run [--out DIR] [--config FILE] [--models beam,shell,solid]
                       [--mesh coarse|default|fine] [--n-modes N] [--attachment base|side]
                       [--alpha-points N] [--frequency-scale S]
                       [--export FORMAT,…|all] [--no-truth]
                       [--skip STUDY,…] [--only STUDY,…] [--no-cache] [--quiet]

Studies (``--skip``/``--only``): convergence, attachment-fit, calculix, control, truth.
Formats (``--export``): those of ``modal_data.formats``, listed at the end of ``--help``.

Exit codes (brm_kernel.cli): 0 success; 1 a self-check failed (the report is written and shows
which); 2 bad input (one line naming the option or config key; also a second run on a locked
--out); 74 an I/O or environment failure (one line naming the path and the reason); 70 an
internal error (one line and the log file holding the traceback).

--out holds the run's outputs as one set (brm_kernel.atomic.output_set): OUT/current links to the
run's generation holding modal/, report/ and export/ (OUT/modal etc. are links through it),
swapped in one step under an exclusive lock on --out, so a reader sees the old run or the new
run, never a mix. A file or directory of the user's named modal, report, export or current in
--out is refused (exit 2), never replaced.
"""

import argparse

from dataclasses import replace

from brm.pipeline import STUDIES, run
from brm.report.config import ConfigError, load_config
from brm_kernel.cli import ArgumentParser, run_cli
from fem.model import family_names
from modal_data.formats import add_layout_options, format_names, formats_help, layout_from_options, parse_formats
from modal_data.formats.units import unit_system


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The main job's options (their ranges are checked by ``brm.report.config.load_config``);
    the export formats are those registered in ``modal_data.formats``."""
    p.epilog = "export formats (--export):\n" + formats_help(format_names())
    p.add_argument("--out", default="out", help="output directory (default: out/)")
    p.add_argument("--config", help="TOML file: bodies, meshes, attachment, layout, n_modes, alpha grid, "
                                    "frequency scale (keys in brm/report/config.py)")
    p.add_argument("--models", help=f"comma-separated element families, of {','.join(family_names())} "
                                    "(default: all)")
    p.add_argument("--mesh", help="mesh level coarse|default|fine (default: default)")
    p.add_argument("--n-modes", type=int, dest="n_modes", help="cantilever modes per body, 5..50 (default 20)")
    p.add_argument("--attachment", help="base (the z = 0 face, default) or side (a clamped patch on the wall)")
    p.add_argument("--alpha-points", type=int, dest="alpha_points",
                   help="gimbal angles on [0, π] for the free-free sweep (default 181)")
    p.add_argument("--frequency-scale", type=float, dest="frequency_scale",
                   help="multiply every modal ω fed to the dynamics by S (the thesis used 0.1); "
                        "the modal files keep the FE values (default 1)")
    p.add_argument("--export", default="", help=f"also write each FE set as {','.join(format_names())} "
                                                "(comma-separated, or all) into OUT/export/ (default: none)")
    p.add_argument("--damping-ratio", type=float, default=None, dest="damping_ratio", metavar="ZETA",
                   help="modal damping ratio ζ of every mode written into the --export files (default 0)")
    p.add_argument("--units", default="SI", metavar="NAME",
                   help="unit system of the Craig–Bampton --export files (SI, mm-t-s, in-lbf-s; default SI)")
    add_layout_options(p, reading=False)
    p.add_argument("--no-truth", action="store_true", dest="no_truth",
                   help="skip the full FE free-free model of the assembled spacecraft (the n vs 2n convergence "
                        "estimate still runs)")
    p.add_argument("--skip", default="", help=f"comma-separated studies to leave out, of {','.join(STUDIES)} "
                                              "(their report sections say so)")
    p.add_argument("--only", default=None, help="comma-separated studies to run, the others left out "
                                                "(the modal files, the α sweep and the report always run)")
    p.add_argument("--no-cache", action="store_true", dest="no_cache",
                   help="recompute every study instead of reusing OUT/.cache (keyed by code, configuration, modal sets)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")



def parse_args(argv, prog: str = "pipeline.py"):
    """``argv`` parsed as ``python pipeline.py`` takes it (``prog`` names the command in messages)."""
    p = ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0],
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return p.parse_args(argv)


def main(args) -> int:
    """Run the main job with parsed ``args``; the exit code of the module doc."""
    prog = getattr(args, "command_prog", "pipeline.py")
    return run_cli(prog, lambda: run(replace(load_config(args), skip=skipped_studies(args), use_cache=not args.no_cache),
                                     parse_formats(args.export, "--export"), _export_options(args)),
                   log_dir=args.out or None)


def _export_options(args) -> dict:
    """modal_data.formats.export's keywords from the --damping-ratio, --units and layout options."""
    unit_system(args.units, "--units")  # refused by name before the run, not after the eigen solves
    return {"damping_ratio": args.damping_ratio, "layout": layout_from_options(args), "units": args.units}


def _study_list(text: str, option: str) -> list:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in STUDIES]
    if bad:
        raise ConfigError(f"{option} = {text!r} is not allowed: {bad[0]!r} is not a study; allowed: a "
                          f"comma-separated subset of {','.join(STUDIES)}")
    return names


def skipped_studies(args) -> tuple:
    """The studies the run leaves out: those named by ``--skip``, and with ``--only`` every study it
    does not name (both may be given; a study in both is skipped). In :data:`STUDIES` order."""
    skip = set(_study_list(args.skip, "--skip"))
    if args.only is not None:
        skip |= set(STUDIES) - set(_study_list(args.only, "--only"))
    return tuple(n for n in STUDIES if n in skip)
