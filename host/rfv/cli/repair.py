"""`rfv repair FILE.mcap [-o OUT.mcap]`: a killed, cut or damaged capture rewritten as a closed
MCAP file (summary, indexes, footer) with everything intact in it, for tools that need the
summary (the official mcap reader's make_reader). rfv's own commands read such files without it.
"""

from __future__ import annotations

from pathlib import Path

from rfv.cli._paths import add_overwrite

#: no linear algebra here: one OpenBLAS thread (rfv.cli._one_blas_thread)
BLAS_THREADS = 1

HELP = "rewrite a killed or damaged capture as a closed MCAP file (everything intact in it)"


def register(subparsers) -> None:
    p = subparsers.add_parser("repair", help=HELP, description=__doc__.splitlines()[0] + " " +
                              " ".join(__doc__.splitlines()[1:]).strip())
    p.add_argument("capture", metavar="FILE.mcap")
    p.add_argument("-o", "--output", metavar="OUT.mcap",
                   help="the repaired file (default: FILE.repaired.mcap beside FILE)")
    add_overwrite(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.capture.repair import repair
    from rfv.cli._paths import atomic_output, output_file

    src = Path(args.capture)
    out = Path(args.output) if args.output else src.with_name(src.stem + ".repaired.mcap")
    out = output_file(out, ".mcap", overwrite=args.overwrite, inputs=[src])
    with atomic_output(out) as tmp:
        cap = repair(str(src), str(tmp))
    note = cap.notice()
    n = sum(cap.counts.values())
    print(f"rfv repair: {src}: {cap.state}" + (f" ({note})" if note else "") + ".")
    for line in cap.damage_report():
        print(f"rfv repair: damage: {line}")
    print(f"rfv repair: wrote {out}: {n} messages, {len(cap.raw.data)} raw bytes, "
          f"{cap.duration_s:.1f} s, closed (summary, indexes, footer)")
    return 0
