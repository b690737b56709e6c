"""`rfv identify`: estimate the model's inertial and dissipative parameters from captures (paper
Sec. 6.2) and turn them into coefficient bounds for control (Sec. 6.1).

Each capture (MCAP or raw bytes) is cut into segments where the wheels are on the ground and the
INS is fresh; the model is fitted to all segments jointly (output error, Levenberg-Marquardt).
Writes identified.toml (loadable by every --params option), coefficients.toml, report.md and one
PNG per segment to the output directory. See docs/identify.md.
"""

from __future__ import annotations

import math
import sys
import time

from rfv.errors import RfvError


def register(subparsers) -> None:
    p = subparsers.add_parser("identify", help="estimate model parameters from captures; coefficient bounds for control",
                              description=__doc__.splitlines()[0])
    from rfv.identify.fit import DEFAULT_FIT, REL_SE_MAX

    p.add_argument("captures", nargs="+", metavar="CAPTURE", help="MCAP captures (rfv record) or raw byte files")
    p.add_argument("--params", default="set1", metavar="set1|set2|FILE.toml",
                   help="start parameters; the ones not fitted are held at these values (default set1)")
    p.add_argument("--fit", default=",".join(DEFAULT_FIT), metavar="KEY,KEY...",
                   help=f"parameters to estimate (default {','.join(DEFAULT_FIT)})")
    p.add_argument("--fix", action="append", default=[], metavar="KEY=VALUE",
                   help="hold KEY at VALUE (SI) and do not fit it; repeatable")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes over segments (default 1)")
    p.add_argument("--max-rel-se", type=float, default=REL_SE_MAX, metavar="F",
                   help=f"relative standard error above which a parameter is reported not identifiable "
                        f"(default {REL_SE_MAX:g})")
    p.add_argument("--coverage", type=float, default=3.0, metavar="K",
                   help="coefficient bounds are value -/+ K standard errors (default 3)")
    p.add_argument("--min-segment", type=float, default=None, metavar="S",
                   help="shortest usable segment [s] (default 2)")
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=run)


def _parse_fix(items, keys) -> dict:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise RfvError(f"--fix {item!r}: expected KEY=VALUE")
        if name not in keys:
            raise RfvError(f"--fix: unknown parameter {name!r} (parameters: {', '.join(keys)})")
        try:
            v = float(value)
        except ValueError:
            raise RfvError(f"--fix {name}: not a number: {value!r}") from None
        if not math.isfinite(v):
            raise RfvError(f"--fix {name}: must be finite, got {value!r}")
        out[name] = v
    return out


def run(args) -> int:
    from pathlib import Path

    from rfv.identify import fit as F
    from rfv.identify.report import write_report
    from rfv.identify.segments import MIN_SEGMENT_S, load_segments
    from rfv.model.params import KEYS, load_params

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise RfvError(f"{out}: exists and is not a directory")
    if not out.exists() and not (out.parent if str(out.parent) else Path(".")).is_dir():
        raise RfvError(f"{out}: parent directory does not exist")
    if args.jobs < 1:
        raise RfvError(f"--jobs must be >= 1, got {args.jobs}")
    if not (args.max_rel_se > 0 and math.isfinite(args.max_rel_se)):
        raise RfvError(f"--max-rel-se must be > 0, got {args.max_rel_se}")
    if not (args.coverage > 0 and math.isfinite(args.coverage)):
        raise RfvError(f"--coverage must be > 0, got {args.coverage}")
    min_seg = MIN_SEGMENT_S if args.min_segment is None else args.min_segment
    if not (min_seg > 0 and math.isfinite(min_seg)):
        raise RfvError(f"--min-segment must be > 0 s, got {args.min_segment}")
    start = load_params(args.params)
    fixed = _parse_fix(args.fix, KEYS)
    if fixed:
        start = start.replace(**fixed)
    keys = [k.strip() for k in args.fit.split(",") if k.strip()]
    for k in keys:
        if k not in KEYS:
            raise RfvError(f"--fit: unknown parameter {k!r} (parameters: {', '.join(KEYS)})")
    if len(set(keys)) != len(keys):
        raise RfvError("--fit: a parameter is named twice")
    keys = [k for k in keys if k not in fixed]
    if not keys:
        raise RfvError("nothing to fit: every parameter in --fit is also in --fix")
    segments = []
    for path in args.captures:
        segments += load_segments(path, min_seg)
    total = sum(s.duration for s in segments)
    print(f"rfv identify: {len(segments)} segment(s), {total:.1f} s; fitting {','.join(keys)} "
          f"from {args.params}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    r = F.identify(segments, start, keys, jobs=args.jobs, progress=sys.stderr.isatty(), max_rel_se=args.max_rel_se)
    elapsed = time.perf_counter() - t0
    try:
        r.params.check_physical("identified parameters")
    except RfvError as exc:
        print(f"rfv identify: warning: {exc}; identified.toml will not load until the data or the "
              "fixed parameters are checked", file=sys.stderr)
    files = write_report(out, segments, r, list(args.captures), args.coverage, elapsed, args.jobs)
    parts = [f"{k} {getattr(r.params, k):.6g} +/- {r.stderr[k]:.2g}" for k in r.fitted]
    print("rfv identify: " + "; ".join(parts), flush=True)
    for k in r.not_identifiable:
        print(f"rfv identify: {k} is NOT identifiable from these captures ({r.reasons[k]})", flush=True)
    print(f"rfv identify: {r.iterations} iterations in {elapsed:.1f} s; wrote {', '.join(str(f) for f in files)}",
          flush=True)
    return 0
