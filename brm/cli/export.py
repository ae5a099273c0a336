"""``python -m modal_data export SET.json --format F[,G…|all] --out DIR [--damping-ratio Z]
[--interface-grid N] [--spoint-start M] [--interface-components ORDER] [--units NAME]``

Writes the modal set ``SET.json`` (or every member of a collection such as ``thesis.json``)
in the exchange formats of ``modal_data.formats`` that a set alone can give (listed below; a
format that needs the FE model's K and M is written by ``python -m brm run --export``) into DIR,
one ``<name>.<suffix>`` per set and format. ``Z`` is the modal damping ratio ζ written into the
Craig–Bampton damping matrix (default 0). ``N``, ``M``: the NASTRAN ids of A's grid and of mode
1's SPOINT in the OP4/DMIG/.mat/external-superelement files (default GRID 1, SPOINT 1001…), for
an assembly that already uses those ids. ``NAME``: the unit system of those files, SI (default),
mm-t-s or in-lbf-s (``modal_data.formats.units`` states the conversion; the files say which).
Craig–Bampton damping matrix (default 0). The files of one export replace the previous export's
together, whole or not at all, under the lock of DIR: each is a link into ``DIR/.export``, the
export's generation (``brm_kernel.atomic.output_set``).

Exit codes (``brm_kernel.cli``): 0 written; 2 bad input (one line naming the option, file or
key); 74 a file could not be read or written; 70 an internal error (traceback in a log file).
"""

import argparse
from pathlib import Path

from brm_kernel.atomic import exclusive_lock, output_set
from brm_kernel.cli import EXIT_OK, run_cli
from brm_kernel.errors import ModalDataError
from modal_data.formats import (UNIT_SYSTEMS, add_layout_options, export, format_names, formats_help, layout_from_options,
                                parse_formats, read_json_sets)


def add_arguments(e: argparse.ArgumentParser) -> None:
    """The export command's options; the formats (their help lines too) are those registered in
    ``modal_data.formats`` that a set alone gives."""
    names = format_names(needs_fe_model=False)
    e.epilog = "formats:\n" + formats_help(names)
    e.add_argument("set", metavar="SET.json", help="a modal-set or collection JSON")
    e.add_argument("--format", required=True, help=f"comma-separated subset of {','.join(names)}, or all")
    e.add_argument("--out", required=True, help="output directory (created if missing)")
    e.add_argument("--damping-ratio", type=float, default=0.0, dest="damping_ratio",
                   help="modal damping ratio ζ per mode for the Craig–Bampton formats (default 0)")
    add_layout_options(e, reading=False)
    e.add_argument("--units", default="SI", metavar="NAME",
                   help=f"unit system of the Craig–Bampton files ({', '.join(UNIT_SYSTEMS)}; default SI; "
                        "MBDyn, UFF, VTU stay SI)")


def main(args) -> int:
    """Run with parsed ``args``; the exit code of the module doc."""
    return run_cli("modal_data export", lambda: _export(args))


def _export(args) -> int:
    formats = parse_formats(args.format, allowed=format_names(needs_fe_model=False))
    if not formats:
        raise ModalDataError("--format", "is empty; name at least one format")
    path = Path(args.set)
    if not path.is_file():
        raise ModalDataError("SET.json", "does not exist", file=path)
    if path.suffix.lower() != ".json":
        raise ModalDataError("SET.json", f"takes a modal-set or collection JSON, not a {path.suffix} file; a "
                                         "Craig–Bampton file (OP4, DMIG, .mat, .asm) is read by python -m brm freefree, "
                                         "or in Python by modal_data.formats.read_set (then export() it)", file=path)
    sets = read_json_sets(path).values()
    layout = layout_from_options(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with exclusive_lock(out), output_set(out, ".export") as g:
        for s in sets:
            for fmt in formats:
                written += [out / p.relative_to(g) for p in export(s, fmt, g, damping_ratio=args.damping_ratio, layout=layout,
                                                                  units=args.units)]
    print("\n".join(map(str, written)))
    return EXIT_OK

