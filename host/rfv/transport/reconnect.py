"""A port that survives being unplugged: reads, notices the loss, reopens the same path."""

from __future__ import annotations

import time
from typing import Callable

import serial

from rfv.errors import RfvError
from rfv.transport.events import LinkEvent
from rfv.transport.port import DEFAULT_BAUD, open_port


def _is_socket(port) -> bool:
    """A port opened from a socket:// URL (pyserial's protocol_socket handler)."""
    return type(port).__module__ == "serial.urlhandler.protocol_socket"


class ReconnectingPort:
    """Byte source over `open_port` that reopens `port` after it disappears.

    read(max_bytes) returns the bytes received (b"" if none arrived within the read timeout,
    or while the port is gone) and never raises for a lost link: it closes the port, calls
    `on_event(LinkEvent("lost", ...))`, then retries the same path or URL every
    `retry_interval` s; when it opens again it calls `on_event(LinkEvent("reopened",
    gap_s=...))`. The first open is not retried: a port that cannot be opened at the start
    raises RfvError (the user typed something wrong).

    `receive_ns` after each read is the host time (ns since the Unix epoch) at which the
    returned bytes were taken from the port.
    """

    def __init__(self, port: str, baud: int = DEFAULT_BAUD, *,
                 on_event: Callable[[LinkEvent], None] | None = None,
                 retry_interval: float = 0.2, timeout: float = 0.05, exclusive: bool = True):
        self.port = port
        self.baud = baud
        self.retry_interval = retry_interval
        self.timeout = timeout
        self.exclusive = exclusive
        self.on_event = on_event or (lambda event: None)
        self.events: list[LinkEvent] = []
        self.receive_ns = 0
        self.bytes_received = 0
        self._serial: serial.SerialBase | None = None
        self._lost_ns: int | None = None
        self._next_try = 0.0
        self._serial = open_port(port, baud, timeout=timeout, exclusive=exclusive)
        self._emit("opened", f"{baud} baud 8N1")

    @property
    def connected(self) -> bool:
        return self._serial is not None

    @property
    def serial(self) -> serial.SerialBase | None:
        """The open pyserial object, or None while the port is gone."""
        return self._serial

    def _emit(self, kind: str, detail: str = "", gap_s: float | None = None) -> None:
        event = LinkEvent(kind, time.time_ns(), self.port, detail, gap_s)
        self.events.append(event)
        self.on_event(event)

    def _lose(self, exc: BaseException) -> None:
        try:
            self._serial.close()
        except Exception:  # the device is gone; closing may fail too
            pass
        self._serial = None
        self._lost_ns = time.time_ns()
        self._next_try = time.monotonic() + self.retry_interval
        self._emit("lost", str(exc) or type(exc).__name__)

    def _try_reopen(self) -> None:
        now = time.monotonic()
        if now < self._next_try:
            time.sleep(min(self.timeout, self._next_try - now))
            return
        self._next_try = now + self.retry_interval
        try:
            self._serial = open_port(self.port, self.baud, timeout=self.timeout,
                                     exclusive=self.exclusive)
        except RfvError:
            return
        gap = (time.time_ns() - self._lost_ns) / 1e9
        self._lost_ns = None
        self._emit("reopened", f"{self.baud} baud 8N1", gap_s=gap)

    def read(self, max_bytes: int = 65536, wait: float | None = None) -> bytes:
        """Bytes received since the last call (waits at most the read timeout for the first;
        `wait` [s], if shorter: at most that, e.g. for the last read before a deadline)."""
        if self._serial is None:
            self._try_reopen()
            if self._serial is None:
                return b""
        try:
            if wait is not None and wait < self.timeout:
                self._serial.timeout = max(wait, 0.0)
                try:
                    data = self._serial.read(1)
                finally:
                    self._serial.timeout = self.timeout
            else:
                data = self._serial.read(1)
            if data:
                data += self._rest(max_bytes - 1)
        except (serial.SerialException, OSError) as exc:
            self._lose(exc)
            return b""
        self.receive_ns = time.time_ns()
        self.bytes_received += len(data)
        return data

    def _rest(self, max_bytes: int) -> bytes:
        """What else the port holds now, without waiting. A serial port, pty or loop:// counts
        its waiting bytes (in_waiting); pyserial's socket:// reports only readable or not (1 or
        0), so a socket is read with a zero timeout instead: all it holds in one call."""
        if not _is_socket(self._serial):
            waiting = self._serial.in_waiting
            return self._serial.read(min(waiting, max_bytes)) if waiting else b""
        self._serial.timeout = 0
        try:
            return self._serial.read(max_bytes)
        finally:
            self._serial.timeout = self.timeout

    def write(self, data: bytes) -> int:
        """Send bytes to the board; returns 0 (and reports the loss) if the port is gone."""
        if self._serial is None:
            return 0
        try:
            return self._serial.write(data) or 0
        except (serial.SerialException, OSError) as exc:
            self._lose(exc)
            return 0

    def close(self) -> None:
        if self._serial is not None:
            try:
                self._serial.close()
            finally:
                self._serial = None
        self._emit("closed")

    def __enter__(self) -> "ReconnectingPort":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
