"""Helpers of the HIL tests: run a simulated board onto a pseudo-terminal in lockstep and read it
with pyserial, exactly as a host reads a real port, decoding with the host's StreamDecoder."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np
import serial

from rfv.sil import runner
from rfv.sil.board import BoardConfig, SimBoard
from rfv.sil.plant import TRUTH_COLUMNS
from rfv.protocol.stream import StreamDecoder


@dataclass
class HilRun:
    frames: list  # rfv.protocol.stream.Frame, in arrival order
    decoder: StreamDecoder
    truth: np.ndarray  # TRUTH_COLUMNS rows at t = 0 and every tick
    state: dict  # firmware core state at the end
    board: SimBoard
    raw: bytes
    report: runner.RunReport | None = None
    events: list = field(default_factory=list)

    def telemetry(self) -> list:
        return [f for f in self.frames if f.name == "Telemetry"]

    def status(self) -> list:
        return [f for f in self.frames if f.name == "Status"]

    def truth_at(self, t: float, name: str) -> float:
        k = int(round(t / self.board.period))
        return float(self.truth[k, TRUTH_COLUMNS.index(name)])


def run_over_pty(cfg: BoardConfig, duration: float, send=None, baud: int = 230400) -> HilRun:
    """Run ``cfg`` for ``duration`` s in lockstep onto a pty, read it with pyserial.

    ``send``: optional list of (after_n_frames, bytes) the host writes to the port once it has
    decoded that many frames."""
    board = SimBoard(cfg)
    sink = runner.PtySink()
    sink.grace_s = 0.0
    ser = serial.Serial(sink.path, baud, timeout=0.01)
    out: dict = {}

    def target():
        out["rep"] = runner.run(board, sink, duration, realtime=False, linger_s=5.0)

    th = threading.Thread(target=target, daemon=True)
    dec = StreamDecoder()
    frames: list = []
    raw = bytearray()
    pending = sorted(send or [], key=lambda x: x[0])
    th.start()
    try:
        while True:
            alive = th.is_alive()
            data = ser.read(4096)
            if data:
                raw += data
                frames += dec.feed(data)
                while pending and len(frames) >= pending[0][0]:
                    ser.write(pending.pop(0)[1])
                    ser.flush()
            elif not alive:
                break
        th.join()
    finally:
        ser.close()
        sink.close()
    frames += dec.finish()
    state = board.state()
    rep = out.get("rep")
    events = list(board.plant.events)
    board.close()
    return HilRun(frames, dec, board.truth(), state, board, bytes(raw), rep, events)


def wrap(x):
    """Angle difference reduced to [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi
