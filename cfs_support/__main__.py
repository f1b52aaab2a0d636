"""Command line of ``cfs_support``: ``python -m cfs_support identify my.uff [options]``.

``identify`` runs the automatic modal identification of
:func:`cfs_support.modal_test.identify_uff` on a UFF-58 FRF file and writes
the identified modal model (UFF-55 and JSON), a stabilisation diagram
(PNG, SVG), the fit report (text, JSON) and FRF overlays into ``--out``
(:func:`cfs_support.modal_test.write_results`).  The exit status is 0 when
the fit converged, 2 when it did not (the files are written either way, and
the report says which stage stopped and why), 1 on bad input.
"""
from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cfs_support",
                                description="Tools of the executable edition of the 1992 Caltech CFS thesis.")
    sub = p.add_subparsers(dest="command", required=True)
    q = sub.add_parser("identify", help="identify a modal model from a UFF-58 FRF file",
                       description="Automatic modal identification (stabilisation diagram, initial estimates, "
                                   "variable projection, Levenberg-Marquardt) of the FRFs in a UFF-58 file.")
    q.add_argument("file", help="UFF file of type-58 FRF records (one per output/input pair)")
    q.add_argument("--modes", type=int, default=None, metavar="N",
                   help="number of modes (default: the stable poles of the stabilisation diagram)")
    q.add_argument("--band", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="fit only the frequencies from LO to HI Hz")
    q.add_argument("--form", default=None,
                   help="response form if the file's headers do not state it: receptance (compliance, dynamic "
                        "flexibility), mobility, accelerance (inertance)")
    q.add_argument("--out", default="modal_test", metavar="DIR", help="output directory (default: modal_test)")
    q.add_argument("--progress", action="store_true", help="show a progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    if args.command == "identify":
        from .modal_test import identify_uff, write_results

        try:
            res = identify_uff(args.file, args.modes, band_hz=args.band, form=args.form, progress=args.progress)
        except (ValueError, TypeError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        paths = write_results(res, args.out)
        print(res.report_text())
        print("written:")
        for path in paths.values():
            print(f"  {path}")
        return 0 if res.fit.converged else 2
    return 1      # pragma: no cover - argparse refuses other commands


if __name__ == "__main__":
    sys.exit(main())
