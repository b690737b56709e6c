"""Run the `rfv` command as a base install (no extras) would: importing any package of an
optional dependency group fails, as it would if it were not installed.

    python3 tests/support/rfv_base_only.py COMMAND ARGS...

At exit, prints to stderr: ``loaded: NAME,NAME`` listing the optional packages that ended
up in sys.modules (empty when none), ``modules: NAME,...`` with every module imported, so a
test can also check a run without blocking (``RFV_BLOCK=0``): what a command imports, not
only what it survives; and (Linux) ``threads: N``, the threads of the process at exit (native
ones included, e.g. OpenBLAS's pool).
"""

from __future__ import annotations

import atexit
import importlib.abc
import os
import sys

#: Top-level modules of the optional groups ([live], [model], [firmware]).
OPTIONAL = ("PySide6", "shiboken6", "pyqtgraph", "foxglove", "sympy", "matplotlib",
            "platformio", "SCons")


class _Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".")[0] in OPTIONAL:
            raise ModuleNotFoundError(f"No module named {fullname!r} (blocked: not in the base install)",
                                      name=fullname)
        return None


def _report() -> None:
    loaded = sorted({m.split(".")[0] for m in sys.modules} & set(OPTIONAL))
    print("loaded: " + ",".join(loaded), file=sys.stderr, flush=True)
    print("modules: " + ",".join(sorted(sys.modules)), file=sys.stderr, flush=True)
    if os.path.isdir("/proc/self/task"):
        print(f"threads: {len(os.listdir('/proc/self/task'))}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    if os.environ.get("RFV_BLOCK", "1") != "0":
        sys.meta_path.insert(0, _Blocker())
    atexit.register(_report)
    from rfv.cli import main
    sys.exit(main(sys.argv[1:]))
