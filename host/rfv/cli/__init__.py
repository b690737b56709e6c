"""The `rfv` command.

Every subcommand is a module in this package with a function ``register(subparsers)``
that adds its parser and sets ``func=run`` (a callable taking the parsed args and
returning an exit status). Modules are discovered, so adding a command touches no
other file.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from rfv import __version__
from rfv.errors import RfvError


def command_names() -> list[str]:
    """The subcommand modules of this package (its .py files, the _private ones left out),
    sorted. A directory listing: pkgutil.iter_modules would import inspect (about 6 ms)."""
    names = set()
    for folder in __path__:
        for entry in os.listdir(folder):
            stem, ext = os.path.splitext(entry)
            if ext == ".py" and stem.isidentifier() and not stem.startswith("_"):
                names.add(stem)
    return sorted(names)


def _named_command(argv: list[str] | None, names: list[str]) -> str | None:
    """The command `argv` runs, if its first argument names one (start-up: only that
    command's module is imported; `rfv --help` and a mistyped command import them all)."""
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] in names:
        return args[0]
    return None


class _Named(BaseException):
    """Ends a command's register() once it has named its parser (see _SummaryParsers); a
    BaseException, so that no `except Exception` in a register() can swallow it."""


class _SummaryParsers:
    """What register() receives when no command is named (`rfv --help`, `rfv`, a mistyped
    command): add_parser adds the command with its one-line help to the real subparsers and
    ends register() there, so the options, with what they import (scenario names, fit
    defaults, radio profiles), are not built: the top-level help lists only names and help
    lines. A command's register() therefore calls add_parser before importing anything."""

    def __init__(self, sub) -> None:
        self._sub = sub

    def add_parser(self, name: str, **kwargs):
        keep = {k: kwargs[k] for k in ("help", "aliases") if k in kwargs}
        self._sub.add_parser(name, **keep)
        raise _Named


def build_parser(argv: list[str] | None = None, summary: bool = False) -> argparse.ArgumentParser:
    """The `rfv` parser: with every command (argv names none) or only the one argv names.
    `summary`: when argv names no command, the commands are added by name and help line only
    (the top-level help prints the same; main() uses this)."""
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
        if register is None:
            continue
        if summary and wanted is None:
            try:
                register(_SummaryParsers(sub))
            except _Named:
                pass
        else:
            register(sub)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt, so that a terminated
    command runs the same clean-up (temporary outputs removed, child processes stopped, a
    recording closed)."""


_terminated = [False]


def terminated() -> bool:
    """True once SIGTERM has asked this command to end (see _on_sigterm)."""
    return _terminated[0]


def _in_qt_loop(frame) -> bool:
    """True when `frame` runs inside a Qt event loop (a slot called from app.exec()): Qt would
    print an exception raised there and go on."""
    while frame is not None:
        if frame.f_code.co_name == "run_live" and frame.f_globals.get("__name__") == "rfv.live.window":
            return True
        frame = frame.f_back
    return False


def _on_sigterm(signum, frame):
    _terminated[0] = True
    if _in_qt_loop(frame):
        from pyqtgraph.Qt import QtCore, QtWidgets
        app = QtWidgets.QApplication.instance()
        if app is not None:
            app.closeAllWindows()  # the window closes as if by its close button (recorder too)
            app.quit()
            # and again once the loop runs: a signal during the window's setup comes before
            # app.exec(), where quit() does nothing
            QtCore.QTimer.singleShot(0, app.quit)
            return
    raise Terminated()


def _one_blas_thread(func) -> None:
    """For a command whose module sets ``BLAS_THREADS = 1`` (it does no linear algebra):
    numpy's OpenBLAS starts a thread per core when numpy is imported, which costs start-up
    CPU time (and wall time on a loaded machine) for nothing; OPENBLAS_NUM_THREADS=1, unless
    the user has set it or numpy is already imported (then it has no effect)."""
    module = sys.modules.get(getattr(func, "__module__", "") or "")
    if getattr(module, "BLAS_THREADS", None) == 1 and "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main(argv: list[str] | None = None) -> int:
    from rfv import children

    children.from_env()  # started by another rfv command: die with it
    if (sys.argv[1:] if argv is None else list(argv)) == ["--version"]:
        print(f"rfv {__version__}")  # what argparse's version action prints, no command imported
        return 0
    parser = build_parser(argv, summary=True)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    _one_blas_thread(args.func)
    old_term = None
    _terminated[0] = False
    try:
        old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread (main() called from a worker thread)
        pass
    try:
        status = args.func(args)
        if terminated():  # a window closed by SIGTERM: the command ended early
            raise Terminated()
    except RfvError as exc:
        print(f"rfv {args.command}: {exc}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"rfv {args.command}: terminated", file=sys.stderr)
        return 143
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
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
    return int(status or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
