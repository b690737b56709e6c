"""Running a simulated board onto a pseudo-terminal or a file, in lockstep or in real time.

* ``PtySink``: ``os.openpty()``; the slave is put in raw mode and its path is what a host opens
  (``rfv live --port PATH``, pyserial). The board writes the radio bytes to the master and reads
  what the host writes (commands) from it. The sink keeps its own slave descriptor open so that
  a host may close and reopen the port. Opening a port flushes what was buffered (pyserial does
  tcflush), so in lockstep the board first waits for a host to open the port, then paces itself
  by its reader (it writes only while less than 2 KB are unread: nothing is lost and the stream
  is the same for a seed). A host that reads nothing for ``stall_s`` (2 s) has gone: its unread
  bytes are dropped (counted) and lockstep waits for the next host to open the port; in real time a full pty drops bytes (counted), as a USB-serial
  adapter whose host stopped reading would.
* ``FileSink``: the byte stream to a file (what ``rfv decode`` reads).

Lockstep: as fast as the machine allows, deterministic for a seed. Real time: one period every
2 ms of wall time (``time.sleep`` to each deadline, no busy wait on a shared machine); the
lateness of every tick against its deadline is measured and reported as the jitter.
"""

from __future__ import annotations

import fcntl
import os
import select
import sys
import termios
import time
import tty
from dataclasses import dataclass, field

import numpy as np

from rfv.sil.board import SimBoard


class PtySink:
    def __init__(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        attrs = termios.tcgetattr(self.slave)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(self.slave, termios.TCSANOW, attrs)
        self._attrs = termios.tcgetattr(self.slave)
        self.path = os.ttyname(self.slave)
        fl = fcntl.fcntl(self.master, fcntl.F_GETFL)
        fcntl.fcntl(self.master, fcntl.F_SETFL, fl | os.O_NONBLOCK)
        self.dropped = 0
        self.written = 0
        self.grace_s = 0.6
        #: s with bytes waiting and none of them read: the host has gone (closed the port or
        #: stopped reading; the slave end stays open here, so no hang-up tells it). A blocking
        #: write then drops the unread bytes instead of waiting for ever.
        self.stall_s = 2.0
        self.hosts_lost = 0  # times a blocking write found the host gone
        self.host_lost = False  # set by such a write; the lockstep loop waits for the next host

    def wait_for_host(self, stop=None) -> None:
        """Block until a host has opened and configured the port (pyserial sets its baud rate,
        which changes the slave's termios from the raw defaults) or written to it."""
        while not (stop is not None and stop.is_set()):
            if termios.tcgetattr(self.slave) != self._attrs:
                return
            r, _, _ = select.select([self.master], [], [], 0.05)
            if r:
                return

    def write(self, data: bytes, block: bool) -> None:
        if block and not self._room_for_the_host():
            self.dropped += len(data)
            return
        view = memoryview(data)
        while view:
            try:
                n = os.write(self.master, view)
                self.written += n
                view = view[n:]
            except BlockingIOError:
                if not block:
                    self.dropped += len(view)
                    return
                select.select([], [self.master], [], 0.05)

    def _room_for_the_host(self) -> bool:
        """Lockstep: pace by the reader. The tty layer keeps only ~4 KB unread, so wait until
        the host has read enough (the pty moves bytes asynchronously, hence margin). False when
        nothing was read for ``stall_s``: the unread bytes are dropped (counted in ``dropped``),
        the port's settings are put back so that the next host's open is seen, and
        ``host_lost`` is set."""
        waiting, since, pause = self.unread(), time.monotonic(), 0.0005
        while waiting > 2048:
            time.sleep(pause)
            now = self.unread()
            if now < waiting:  # the host reads
                waiting, since, pause = now, time.monotonic(), 0.0005
            elif time.monotonic() - since >= self.stall_s:
                termios.tcflush(self.slave, termios.TCIFLUSH)
                termios.tcsetattr(self.slave, termios.TCSANOW, self._attrs)
                self.dropped += waiting
                self.hosts_lost += 1
                self.host_lost = True
                return False
            else:
                pause = min(2 * pause, 0.01)  # a stalled host costs no CPU
        return True

    def read(self) -> bytes:
        try:
            return os.read(self.master, 4096)
        except (BlockingIOError, OSError):
            return b""

    def unread(self) -> int:
        """Bytes written that the host has not read yet."""
        import array
        buf = array.array("i", [0])
        try:
            fcntl.ioctl(self.slave, termios.FIONREAD, buf, True)
        except OSError:
            return 0
        return buf[0]

    def drain(self, timeout: float) -> None:
        """Wait (up to timeout s) until the host has read everything."""
        end = time.monotonic() + timeout
        quiet = 0
        while quiet < 5 and time.monotonic() < end:  # the pty moves bytes asynchronously
            time.sleep(0.02)
            quiet = quiet + 1 if self.unread() == 0 else 0
        # a reader may hold bytes it has taken from the kernel but not yet returned (pyserial's
        # read(n) with a timeout); closing now would make its next read fail and lose them
        time.sleep(min(self.grace_s, max(0.0, end - time.monotonic())))

    def close(self) -> None:
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


class TruthCsv:
    """The simulated truth streamed to a CSV file (header TRUTH_COLUMNS, ``%.10g``), as
    ``SimBoard.stream_truth`` hands it over: rows are buffered ``block`` at a time, so memory
    stays flat however long the run. Callable: ``sink(row)``."""

    def __init__(self, path, columns, block: int = 5000):
        self.path = str(path)
        self._f = open(path, "w")
        self._f.write(",".join(columns) + "\n")
        self._rows: list = []
        self._block = block
        self.rows = 0

    def __call__(self, row) -> None:
        self._rows.append(row)
        if len(self._rows) >= self._block:
            self._write()

    def _write(self) -> None:
        if self._rows:
            np.savetxt(self._f, np.asarray(self._rows, dtype=float), delimiter=",", fmt="%.10g")
            self.rows += len(self._rows)
            self._rows = []

    def close(self) -> None:
        """Write what is buffered and close the file."""
        try:
            self._write()
        finally:
            self._f.close()


class FileSink:
    has_host = False  # nothing to read: the lockstep loop need not stop for host bytes

    def __init__(self, path):
        self.path = str(path)
        self._f = open(path, "wb")
        self.dropped = 0
        self.written = 0

    def write(self, data: bytes, block: bool) -> None:
        self._f.write(data)
        self.written += len(data)

    def read(self) -> bytes:
        return b""

    def drain(self, timeout: float) -> None:
        self._f.flush()

    def close(self) -> None:
        self._f.close()


@dataclass
class RunReport:
    ticks: int = 0
    sim_s: float = 0.0
    wall_s: float = 0.0
    bytes_out: int = 0
    dropped: int = 0
    lateness_us: list = field(default_factory=list)  # real time only
    interrupted: bool = False  # stopped by Ctrl-C / SIGINT

    @property
    def factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("inf")

    def jitter(self) -> dict:
        if not self.lateness_us:
            return {}
        a = np.asarray(self.lateness_us)
        return {"mean_us": float(a.mean()), "p99_us": float(np.percentile(a, 99)), "max_us": float(a.max()),
                "late_ticks": int((a > 2000.0).sum())}

    def summary(self) -> str:
        s = ("interrupted after " if self.interrupted else "") + (f"{self.ticks} ticks = {self.sim_s:.3f} s simulated in {self.wall_s:.3f} s wall "
             f"({self.factor:.1f}x real time), {self.bytes_out} bytes out")
        if self.dropped:
            s += f", {self.dropped} bytes dropped (port not read)"
        j = self.jitter()
        if j:
            s += (f"; real-time jitter: mean {j['mean_us']:.0f} us, p99 {j['p99_us']:.0f} us, "
                  f"max {j['max_us']:.0f} us, {j['late_ticks']} ticks later than one period")
        return s


def run(board: SimBoard, sink, duration: float | None, realtime: bool, stop=None,
        linger_s: float = 5.0) -> RunReport:
    """Run ``board`` for ``duration`` s (None: until ``stop`` is set) into ``sink``."""
    rep = RunReport()
    n_ticks = None if duration is None else int(round(duration / board.period))
    period = board.period
    board.prepare()  # the first block planned before the clock starts (the compiled physics loaded)
    start = time.perf_counter()
    try:
        _loop(board, sink, n_ticks, realtime, stop, rep, start)
    except KeyboardInterrupt:
        rep.interrupted = True
    finally:
        rep.wall_s = time.perf_counter() - start
        rep.sim_s = rep.ticks * period
    try:
        if not rep.interrupted:
            tail = board.flush_radio()
            if tail:
                sink.write(tail, block=True)
            sink.drain(linger_s)
    finally:
        rep.bytes_out = sink.written
        rep.dropped = sink.dropped
    return rep


def _loop(board, sink, n_ticks, realtime, stop, rep, start) -> None:
    if not realtime:
        _lockstep_loop(board, sink, n_ticks, stop, rep)
        return
    period = board.period
    deadline = start
    while (n_ticks is None or rep.ticks < n_ticks) and not (stop is not None and stop.is_set()):
        if realtime:
            deadline += period
            now = time.perf_counter()
            if deadline > now:
                time.sleep(deadline - now)
            rep.lateness_us.append((time.perf_counter() - deadline) * 1e6)
        host = sink.read()
        if host:
            board.host_write(host)
        out = board.step()
        rep.ticks += 1
        if out:
            sink.write(out, block=not realtime)


#: Lockstep onto a port a host writes to: periods run between two reads of the host's bytes at
#: most (the board runs them in few C calls when no host bytes wait; a host byte read is
#: delivered at the next period, as in the period-by-period loop). A sink no host writes to
#: (``FileSink``, ``has_host = False``) is run a planned block (``board.block``) at a time.
LOCKSTEP_CHUNK = 25


def _lockstep_loop(board, sink, n_ticks, stop, rep) -> None:
    """The lockstep loop of :func:`_loop` with its lookups hoisted (it is the hot loop)."""
    advance, read, write, host_write = board.advance, sink.read, sink.write, board.host_write
    stopped = stop.is_set if stop is not None else (lambda: False)
    chunk = LOCKSTEP_CHUNK if getattr(sink, "has_host", True) else max(LOCKSTEP_CHUNK, board.block)
    n = rep.ticks
    while (n_ticks is None or n < n_ticks) and not stopped():
        host = read()
        if host:
            host_write(host)
        k, out = advance(chunk if n_ticks is None else min(chunk, n_ticks - n))
        n += k
        rep.ticks = n
        if out:
            write(out, True)
            if getattr(sink, "host_lost", False):  # lockstep runs as fast as a host reads: wait for one
                sink.host_lost = False
                print(f"rfv sil: the host stopped reading at {n * board.period:.3f} s of board time "
                      f"({sink.dropped} bytes dropped in all); waiting for a host to open {sink.path}",
                      file=sys.stderr, flush=True)
                sink.wait_for_host(stop)
