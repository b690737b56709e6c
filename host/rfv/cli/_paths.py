"""Output paths of the subcommands: one rule for all of them.

* Checked before any work is done (so a long run never fails at its very end on a typo in -o):
  the directory exists and is writable, the name has the right suffix.
* An existing file is replaced only with ``--overwrite`` (`add_overwrite`); without it the
  command refuses (``run.csv exists (use --overwrite to replace it)``), as ``rfv record`` does.
* An output that is one of the command's inputs is refused, with or without ``--overwrite``.
* Outputs are written to a temporary file beside the target (``.NAME.XXXXXXXX.SUFFIX``, same
  directory and file system) and renamed over it only when complete (`atomic_output`): a
  full disk, a file-size limit, an error or Ctrl-C leaves no partial file and the old file,
  if any, unchanged.

``rfv record`` and ``rfv live --record`` are the one exception to the temporary file: a
recording is written in place and flushed every 0.5 s so that a crash keeps it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path

from rfv.errors import RfvError

OVERWRITE_HELP = "replace output files that exist (default: refuse)"


def add_overwrite(parser) -> None:
    """The --overwrite option every command with an output file has."""
    parser.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def output_file(path: str | Path, suffix: str | None = None, *, overwrite: bool = False,
                inputs=()) -> Path:
    """`path` as a Path if a file can be written there (and, given `suffix`, ends in it);
    refuses an existing file unless `overwrite` and any of the paths in `inputs`."""
    out = Path(path)
    if suffix and out.suffix.lower() != suffix:
        raise RfvError(f"{out}: output file must end in {suffix}")
    parent = out.parent if str(out.parent) else Path(".")
    if out.is_dir():
        raise RfvError(f"{out}: is a directory")
    if not parent.is_dir():
        raise RfvError(f"{out}: directory {parent} does not exist")
    for src in inputs:
        if src is not None and Path(src).exists() and _same(out, Path(src)):
            raise RfvError(f"{out}: is also the input {src}; refusing to overwrite an input "
                           "(choose another output file)")
    if not os.access(parent, os.W_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise RfvError(f"{out}: not writable")
    if out.exists() and not overwrite:
        raise RfvError(f"{out} exists (use --overwrite to replace it)")
    return out


def write_error(path: Path, exc: OSError) -> RfvError:
    """The one-line error of a failed output write."""
    reason = os.strerror(exc.errno) if exc.errno else str(exc)
    if exc.errno in (errno.EFBIG, errno.ENOSPC, errno.EDQUOT):
        reason += " (disk full or file-size limit)"
    return RfvError(f"writing {path} failed: {reason}; {_left(path)}")


def _left(path: Path) -> str:
    return ("nothing was written (the existing file is unchanged)" if path.exists()
            else "nothing was written (no partial file left)")


@contextlib.contextmanager
def atomic_output(path: str | Path):
    """Yield a temporary path beside `path` (same suffix); when the block ends normally the
    file is fsync'ed and renamed to `path`; when it raises, the temporary file is removed and
    an OSError becomes one RfvError line."""
    out = Path(path)
    parent = out.parent if str(out.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=parent)
    except OSError as exc:
        raise write_error(out, exc) from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        _finish(tmp, out)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):
            raise write_error(out, exc) from None
        if isinstance(exc, RfvError) and f"{tmp}: " in str(exc):  # a writer's own message
            reason = str(exc).split(f"{tmp}: ", 1)[1]
            raise RfvError(f"writing {out} failed: {reason}; {_left(out)}") from None
        raise


def _finish(tmp: Path, out: Path) -> None:
    mode = 0o666 & ~_umask()
    if out.exists():
        mode = out.stat().st_mode & 0o7777
    os.chmod(tmp, mode)
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, out)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
