"""Live telemetry window: `LiveWindow`, `open_live_window(source, ...)`, `run_live(...)`.

The window's names are loaded on first use, so importing a light submodule of this package
(rfv.live.qt_check, which runs before Qt is known to work) does not import Qt.
"""

_WINDOW_NAMES = ("COLUMNS", "PLOTS", "LiveWindow", "open_live_window", "run_live")

__all__ = list(_WINDOW_NAMES)


def __getattr__(name):
    if name in _WINDOW_NAMES:
        from rfv.live import window
        return getattr(window, name)
    raise AttributeError(f"module 'rfv.live' has no attribute {name!r}")
