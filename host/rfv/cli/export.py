"""`rfv export`: the decoded telemetry table of a capture as .csv, .npz or .mat."""

from __future__ import annotations

from rfv.cli._paths import add_overwrite

#: no linear algebra here: one OpenBLAS thread (rfv.cli._one_blas_thread)
BLAS_THREADS = 1

HELP = "write the decoded telemetry table of a capture (.csv, .npz or .mat)"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export", help=HELP,
        description=HELP + ". Columns: rfv.protocol.table.TELEMETRY_COLUMNS (SI units, angles "
        "and t_board unwrapped, one 0/1 column per flag bit) plus t_host, the host receive "
        "time [s since the Unix epoch]. Exit status 1: the capture is damaged; the table "
        "holds everything intact and each damaged stretch is listed on stderr.")
    p.add_argument("capture", metavar="FILE.mcap")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output file: .csv, .npz (numpy) or .mat (MATLAB)")
    add_overwrite(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.cli._capture import damage_status, open_capture
    from rfv.capture.analysis import decode_capture, table_with_host_time
    from rfv.cli._paths import atomic_output, output_file
    from rfv.protocol.table import check_path, write_table

    check_path(args.output)
    out = output_file(args.output, overwrite=args.overwrite, inputs=[args.capture])
    cap = open_capture(args.capture, "export")
    big = len(cap.raw.data) > 4 * 2**20
    with _progress(big) as bar:
        bar.set_postfix_str("decoding")
        table = table_with_host_time(cap, decode_capture(cap))
        bar.update()
        bar.set_postfix_str(f"writing {args.output}")
        with atomic_output(out) as tmp:
            write_table(tmp, table)
        bar.update()
    print(f"wrote {len(table)} samples ({len(table.dtype.names)} columns) to {args.output}")
    return damage_status(cap)


class _NoBar:
    """The progress bar of a small export: nothing to show (and tqdm not imported)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass

    def set_postfix_str(self, text: str) -> None:
        pass

    def update(self) -> None:
        pass


def _progress(big: bool):
    """A two-step progress bar on stderr for a big capture (tqdm: shown on a terminal only)."""
    if not big:
        return _NoBar()
    from tqdm import tqdm
    return tqdm(total=2, desc="export", unit="step", disable=None, leave=False)
