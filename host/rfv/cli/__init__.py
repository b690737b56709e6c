"""The `rfv` command.

Every subcommand is a module in this package with a function ``register(subparsers)``
that adds its parser and sets ``func=run`` (a callable taking the parsed args and
returning an exit status). Modules are discovered, so adding a command touches no
other file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from rfv import __version__
from rfv.errors import RfvError


def command_names() -> list[str]:
    """The subcommand modules of this package, sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))


def _named_command(argv: list[str] | None, names: list[str]) -> str | None:
    """The command `argv` runs, if its first argument names one (start-up: only that
    command's module is imported; `rfv --help` and a mistyped command import them all)."""
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] in names:
        return args[0]
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rfv",
        description="Telemetry, capture, model and simulated board for the rolling-flying vehicle.",
    )
    parser.add_argument("--version", action="version", version=f"rfv {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = command_names()
    wanted = _named_command(argv, names)
    for name in names if wanted is None else [wanted]:
        module = importlib.import_module(f"{__name__}.{name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        status = args.func(args)
    except RfvError as exc:
        print(f"rfv {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rfv {args.command}: interrupted", file=sys.stderr)
        return 130
    except (FileNotFoundError, IsADirectoryError, PermissionError, NotADirectoryError) as exc:
        name = exc.filename if exc.filename is not None else ""
        print(f"rfv {args.command}: {exc.strerror}: {name}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"rfv {args.command}: {exc}", file=sys.stderr)
        return 2
    return int(status or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
