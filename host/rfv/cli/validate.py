"""`rfv validate`: compare a capture with the model, as in paper Sec. 5 (Figs. 4-7).

Takes the initial conditions from the capture, simulates with the model (zero inputs), low-pass
filters the measured rates with a zero-phase filter as the paper does, and writes overlay plots
(solid simulated, dashed measured) as PNG plus the RMS error per signal (CSV and markdown).
"""

from __future__ import annotations

from rfv.cli._paths import add_overwrite
from rfv.errors import RfvError


def register(subparsers) -> None:
    p = subparsers.add_parser("validate", help="compare a capture with the model (paper Sec. 5): plots and RMS table",
                              description=__doc__.splitlines()[0])
    p.add_argument("capture", metavar="CAPTURE", help="MCAP capture (rfv record) or raw byte file (rfv decode input)")
    p.add_argument("--params", default="set1", metavar="set1|set2|FILE.toml", help="model parameters (default set1)")
    p.add_argument("-o", "--out", required=True, metavar="REPORT_DIR", help="directory for the PNG files and tables")
    p.add_argument("--start", type=float, default=None, metavar="S",
                   help="take the initial conditions at this time [s] after the first sample (default: first fresh sample)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="compare this long [s] (default: to the end)")
    p.add_argument("--cutoff", type=float, default=15.0, metavar="HZ", help="low-pass cutoff of the rates (default 15 Hz)")
    add_overwrite(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import os
    import shutil
    import tempfile
    from pathlib import Path

    from rfv.cli._paths import write_error
    from rfv.validate.compare import compare
    from rfv.validate.report import REPORT_FILES, display_name, write_report

    out = Path(args.out)
    parent = out.parent if str(out.parent) else Path(".")
    if out.exists() and not out.is_dir():
        raise RfvError(f"{display_name(out)}: exists and is not a directory")
    if not out.exists() and not parent.is_dir():
        raise RfvError(f"{display_name(out)}: parent directory does not exist")
    there = [n for n in REPORT_FILES if (out / n).exists()]
    if there and not args.overwrite:
        raise RfvError(f"{display_name(out / there[0])} exists (use --overwrite to replace the "
                       "report files)")
    c = compare(args.capture, params=args.params, start_s=args.start, duration_s=args.duration, cutoff_hz=args.cutoff)
    # the report is made in a temporary directory beside REPORT_DIR; each file is then renamed
    # into place, so a failed write (disk full) leaves no partial file
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    except OSError as exc:
        raise write_error(out, exc) from None
    try:
        try:
            made = write_report(c, tmp)
            out.mkdir(exist_ok=True)
            files = []
            for f in made:
                os.replace(f, out / f.name)
                files.append(out / f.name)
        except OSError as exc:
            raise write_error(out, exc) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"rfv validate: {c.samples} samples, {c.t[-1]:.2f} s; RMS error: " +
          ", ".join(f"{k} {v:.3g}" for k, v in c.rms.items()))
    print(f"rfv validate: wrote {', '.join(display_name(f) for f in files)}")
    return 0
