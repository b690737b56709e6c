"""Play a capture's received bytes back with their original timing."""

from __future__ import annotations

import time

from rfv.capture.reader import RawStream
from rfv.errors import RfvError

#: Longest single sleep (s) of a replay read, so a reader thread can be stopped promptly.
MAX_WAIT = 0.05


class ReplaySource:
    """Byte source over a capture's /rfv/raw messages, for LiveWindow or any reader.

    read(n) returns the next received message once its time has come: message i is due at
    start + (t_ns[i] - t_ns[0]) / speed (speed 0 or inf: no waiting). Returns b"" while
    waiting (at most MAX_WAIT s per call) and after the end, when `at_end` is True.
    `receive_ns` is the original host receive time of the bytes just returned.
    `sent`: the capture's /rfv/sent messages ((host time ns, bytes), rfv.capture.topics);
    take_sent() returns those sent up to the newest bytes returned (at the end: all).
    """

    def __init__(self, raw: RawStream, speed: float = 1.0, sent=()):
        self.raw = raw
        self._sent = sorted(((int(t), bytes(b)) for t, b in sent), key=lambda m: m[0])
        self._sent_i = 0
        self.speed = float(speed)
        self.i = 0
        self.receive_ns = 0
        self._start: float | None = None
        self._t = raw.t_ns_list  # plain lists: a replay needs no numpy
        self._starts = raw.starts_list
        self.n = len(self._t)
        self._ends = self._starts[1:] + [len(raw.data)]

    @property
    def at_end(self) -> bool:
        return self.i >= self.n

    def due_in(self) -> float:
        """Seconds until the next message is due (<= 0: now)."""
        if self.at_end or self.speed == 0 or self.speed == float("inf"):
            return 0.0
        now = time.monotonic()
        if self._start is None:
            self._start = now
        offset = (self._t[self.i] - self._t[0]) / 1e9 / self.speed
        return self._start + offset - now

    def take_sent(self) -> list[tuple[int, bytes]]:
        i = self._sent_i
        if self.at_end:
            j = len(self._sent)
        else:
            j = i
            while j < len(self._sent) and self._sent[j][0] <= self.receive_ns:
                j += 1
        self._sent_i = j
        return self._sent[i:j]

    def read(self, max_bytes: int = 65536) -> bytes:
        if self.at_end:
            return b""
        wait = self.due_in()
        if wait > 0:
            time.sleep(min(wait, MAX_WAIT))
            if wait > MAX_WAIT:
                return b""
        i = self.i
        self.i += 1
        self.receive_ns = self._t[i]
        return self.raw.data[self._starts[i]:self._ends[i]]


def replay_to_port(raw: RawStream, port, speed: float = 1.0) -> tuple[int, float]:
    """Write every received message to `port` (pyserial object) at its original time
    (scaled by 1/speed). Returns (bytes written, seconds taken)."""
    import queue

    import serial

    src = ReplaySource(raw, speed)
    start = time.monotonic()
    written = 0
    name = getattr(port, "port", None) or getattr(port, "name", "the port")
    try:
        while not src.at_end:
            data = src.read()
            if data:
                port.write(data)
                written += len(data)
        port.flush()
    except (queue.Full, serial.SerialTimeoutException):
        # pyserial's loop:// raises queue.Full where a device raises SerialTimeoutException
        raise RfvError(f"writing to {name} timed out after {written} of {len(raw.data)} bytes: "
                       "nobody is reading the other end (its buffer is full)") from None
    except (serial.SerialException, OSError) as exc:
        raise RfvError(f"writing to {name} failed after {written} of {len(raw.data)} bytes: "
                       f"{exc}") from None
    return written, time.monotonic() - start
