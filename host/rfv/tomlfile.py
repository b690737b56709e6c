"""Reading a TOML file the user named, with one-line errors (rfv.errors.RfvError)."""

from __future__ import annotations

import tomllib
from pathlib import Path

from rfv.errors import RfvError


def read_toml(path: str | Path, what: str) -> dict:
    """The tables of the TOML file `path`; `what` names the kind of file in the error messages
    (e.g. "airframe file"): missing, unreadable, not UTF-8 or not TOML each raise RfvError."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RfvError(f"{path}: no such {what}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RfvError(f"{path}: not a TOML file ({str(exc).splitlines()[0]})") from None
    except OSError as exc:
        raise RfvError(f"{path}: cannot read {what}: {exc.strerror}") from None
