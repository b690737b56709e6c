"""Faults ``rfv sil --inject NAME`` puts on the simulated board, to see ``rfv board check``
(and a user) find them. Names and descriptions only here (the command line lists them without
loading the simulator); :func:`board_keywords` gives the BoardConfig keywords."""

from __future__ import annotations

INJECTIONS = {
    "vn-silent": "the VN-100 unpowered or its TX/RX not connected",
    "vn-rate": "ins_baud 115200 with 800 Hz VN-100 output: the rate does not fit the baud",
    "no-edges": "edge timing not running (no edge times reach the core)",
    "bus-fault": "the previous run ended in a bus fault (fault record kept)",
    "watchdog": "the previous run hung and the watchdog reset the MCU",
    "hse-fail": "HSE did not start: the MCU runs on the HSI",
    "wheel1-stuck": "wheel 1's encoder does not count (unplugged)",
}


def board_keywords(names) -> dict:
    """Board configuration keywords for the faults ``names``: BoardConfig fields, and
    ``firmware`` (rfv_config overrides) for Scenario.board_config."""
    from rfv.sil.sensors.vn100 import Vn100Faults

    out: dict = {}
    for name in names or ():
        if name == "vn-silent":
            out["vn_faults"] = Vn100Faults(silent_windows=[(0.0, 1e9)])
        elif name == "vn-rate":
            out.setdefault("firmware", {})["ins_baud"] = 115200
        elif name == "no-edges":
            out["use_edges"] = False
        elif name in ("bus-fault", "watchdog"):
            kind = "BUS_FAULT" if name == "bus-fault" else "WATCHDOG"
            out.setdefault("resets", []).append((0.05, kind))
        elif name == "hse-fail":
            out["clock_source"] = 1
        elif name == "wheel1-stuck":
            out["stuck_wheels"] = (*out.get("stuck_wheels", ()), 1)
        else:
            raise KeyError(name)
    return out
