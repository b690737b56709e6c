"""Crash-safe MCAP capture writer.

Every `flush_interval` seconds (default 0.5 s) the chunk in progress is closed, written and
fsync'ed, so a recording killed with SIGKILL (or a host that loses power) keeps everything up
to the last flush: at most `flush_interval` s are lost and the file opens with
`rfv.capture.reader.read_capture` (which reads a file without summary up to its last complete
record). `close()` writes the MCAP summary and footer.

A write that fails (disk full, device gone) raises RfvError naming the file, what was kept,
and the error; the file is closed and stays readable up to the last complete chunk.

Signals: in the main thread, SIGINT and SIGTERM that arrive while the writer is in the middle of
a write, a flush or close() are held until it has finished that step and then delivered (Ctrl-C
still stops the recording, a second Ctrl-C during close() waits for the summary to be written;
signals_blocked for each message, signals_held for flush and close),
so the file on disk is always a sequence of complete records: closed with its summary, or
without one and readable up to its last flushed chunk. A recording killed with SIGKILL keeps
everything flushed; `rfv repair` rewrites it with a summary for tools that need one.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time

from mcap.writer import CompressionType, Writer

from rfv import __version__
from rfv.capture import topics
from rfv.errors import RfvError
from rfv.transport.events import LinkEvent


_HELD = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def signals_held():
    """Hold SIGINT and SIGTERM during the block and deliver them after it (main thread only:
    Python runs signal handlers there, so no other thread is interrupted by them). The holding
    handler forwards to the caller's handler once the block is over, so a signal handled while
    the handlers are being put back is delivered, never lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    active = [True]
    old: dict = {}

    def hold(signum, frame):
        if active[0]:
            pending.append(signum)
        else:
            _deliver(signum, frame, old)

    try:
        for s in _HELD:
            old[s] = signal.getsignal(s)
            signal.signal(s, hold)
        yield
    finally:
        active[0] = False
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        if pending:
            _deliver(pending[0], None, old)  # now, with the handler the caller had


@contextlib.contextmanager
def signals_blocked():
    """The cheap form of signals_held for the per-message work: SIGINT and SIGTERM blocked
    for the main thread (pthread_sigmask: two system calls instead of swapping handlers); a
    signal that comes meanwhile stays pending in the kernel and is handled right after. It
    holds off every signal of a single-threaded recorder (rfv record); in a process with other
    threads the kernel may hand the signal to one of them, so flush and close, where the file
    is written, use signals_held."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _deliver(signum: int, frame, old: dict) -> None:
    """Act on `signum` as the handler in `old` would (a Python callable, ignore or default)."""
    h = old.get(signum)
    if callable(h):
        h(signum, frame)
    elif h == signal.SIG_DFL:
        signal.signal(signum, signal.SIG_DFL)
        signal.raise_signal(signum)


class CaptureWriter:
    """Write an rfv capture to `path` (see rfv.capture.topics for the channels).

    path:           output file; an existing file is refused unless `overwrite`.
    metadata:       extra strings for the "rfv.recording" metadata record (port, baud, ...).
    flush_interval: s between chunk flushes (the most a crash can lose).
    stream:         write to this binary file object instead of opening `path` (tests use it
                    to inject write faults); `path` is then only used in messages.
    """

    def __init__(self, path: str, *, metadata: dict[str, str] | None = None,
                 flush_interval: float = 0.5, chunk_size: int = 512 * 1024,
                 overwrite: bool = False, fsync: bool = True, stream=None):
        from rfv.capture import samples  # the protocol-dependent part

        self.path = str(path)
        self.flush_interval = flush_interval
        self._fsync = fsync
        self._samples = samples
        self._encoder = samples.SampleEncoder()
        self.raw_bytes = 0
        self.raw_messages = 0
        self.frames_written = 0
        self.flushed_ns = 0  # host time of the newest message on disk
        self.raw_bytes_flushed = 0  # raw bytes on disk
        self._last_ns = 0
        self._closed = False
        if stream is None:
            mode = "wb" if overwrite else "xb"
            try:
                stream = open(self.path, mode)
            except FileExistsError:
                raise RfvError(f"{self.path} exists (use --overwrite to replace it)") from None
            except OSError as exc:
                raise RfvError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        self._file = stream
        self._mcap = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._channels: dict[str, int] = {}
        self._guard(self._start, metadata or {})
        self._last_flush = time.monotonic()

    # -- setup -------------------------------------------------------------------------
    def _start(self, metadata: dict[str, str]) -> None:
        w = self._mcap
        w.start(profile=topics.PROFILE, library=f"rfv {__version__}")
        raw_schema = w.register_schema(topics.RAW_SCHEMA_NAME, topics.RAW_ENCODING,
                                       topics.RAW_SCHEMA_TEXT)
        self._channels[topics.RAW] = w.register_channel(
            topics.RAW, topics.RAW_ENCODING, raw_schema, {"doc": "bytes as received"})
        for topic, schema_name, schema in self._samples.json_channels():
            sid = w.register_schema(schema_name, "jsonschema", schema)
            self._channels[topic] = w.register_channel(topic, "json", sid)
        meta = {"rfv_version": __version__, "start_ns": str(time.time_ns())}
        meta.update(self._samples.protocol_metadata())
        meta.update({k: str(v) for k, v in metadata.items()})
        w.add_metadata(topics.METADATA_NAME, meta)
        # written, not fsync'ed: there is nothing recorded yet to keep; the first flush with
        # data (or a link event) pushes the header to the disk with it
        self._flush_now(sync=False)

    # -- writing -----------------------------------------------------------------------
    def _guard(self, fn, *args, hold=signals_blocked):
        if self._closed:
            raise RfvError(f"{self.path} is already closed")
        try:
            with hold():
                return fn(*args)
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        self._closed = True
        try:
            self._file.close()
        except OSError:
            pass
        kept = (f"kept {self.raw_bytes_flushed} bytes up to the last flush"
                if self.flushed_ns else "nothing was kept")
        reason = os.strerror(exc.errno) if exc.errno else str(exc)
        raise RfvError(f"writing {self.path} failed: {reason} ({kept}; the file is "
                       "readable up to there)") from None

    def _add(self, topic: str, t_ns: int, data: bytes, publish_ns: int | None = None) -> None:
        self._mcap.add_message(self._channels[topic], log_time=t_ns, data=data,
                               publish_time=t_ns if publish_ns is None else publish_ns)
        self._last_ns = max(self._last_ns, t_ns)

    def write_raw(self, t_ns: int, data: bytes) -> None:
        """Bytes from one read of the port, received at host time `t_ns` (ns, Unix epoch)."""
        self._guard(self._add, topics.RAW, t_ns, bytes(data))
        self.raw_bytes += len(data)
        self.raw_messages += 1
        self.maybe_flush()

    def write_sent(self, t_ns: int, data: bytes) -> None:
        """Bytes the host wrote to the port at host time `t_ns` (ns, Unix epoch) on /rfv/sent
        (the channel is added with its first message)."""
        if topics.SENT not in self._channels:
            self._guard(self._add_sent_channel)
        self._guard(self._add, topics.SENT, t_ns, bytes(data))
        self.maybe_flush()

    def _add_sent_channel(self) -> None:
        w = self._mcap
        sid = w.register_schema(topics.SENT_SCHEMA_NAME, topics.RAW_ENCODING, topics.SENT_SCHEMA_TEXT)
        self._channels[topics.SENT] = w.register_channel(topics.SENT, topics.RAW_ENCODING, sid,
                                                         {"doc": "bytes as sent by the host"})

    def write_frames(self, t_ns: int, frames, table=None) -> None:
        """Decoded frames (rfv.protocol.stream.Frame) completed by the read at `t_ns`;
        `table`: their telemetry rows if the caller already has them
        (SampleEncoder.telemetry_rows / rfv.capture.stream_table.TelemetryAccumulator)."""
        if not frames:
            return
        if not self._encoder.prepared and self._encoder.carries_telemetry(frames):
            self._guard(self._encoder.prepare)  # the first telemetry: its imports, signals held
        for name, data, publish_ns in self._encoder.encode(frames, t_ns, table):
            topic = topics.topic_for(name)
            if topic in self._channels:  # host-to-board frames stay in /rfv/raw only
                self._guard(self._add, topic, t_ns, data, publish_ns)
                self.frames_written += 1

    def write_message(self, topic: str, t_ns: int, data: bytes,
                      publish_ns: int | None = None) -> None:
        """An already encoded message on one of the capture's topics (rfv.capture.topics),
        e.g. when converting or synthesising captures; log time `t_ns`."""
        if topic not in self._channels:
            raise RfvError(f"{self.path}: no channel {topic}")
        self._guard(self._add, topic, t_ns, bytes(data), publish_ns)
        if topic == topics.RAW:
            self.raw_bytes += len(data)
            self.raw_messages += 1
        self.maybe_flush()

    def telemetry_rows(self, frames, t_host_s: float | None = None):
        """Table rows of the telemetry in `frames` (pass them back to write_frames); t_host_s:
        their host receive time [s]."""
        return self._encoder.telemetry_rows(frames, t_host_s)

    def write_event(self, event: LinkEvent) -> None:
        """A link event; flushed at once so a gap is on disk even if the host dies next (the
        "closed" event that ends a recording is flushed to the OS but not fsync'ed: close(),
        which follows it, fsyncs it with the summary). Ignored after close() or a failed write
        (nothing more can be recorded)."""
        if self._closed:
            return
        self._encoder.link_event(event)
        self._guard(self._add, topics.LINK, event.t_ns, event.to_json())
        self._guard(self._flush_now, event.kind != "closed", hold=signals_held)

    def maybe_flush(self) -> None:
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Close the chunk in progress and push it to the disk (fsync)."""
        self._guard(self._flush_now, hold=signals_held)

    def _flush_now(self, sync: bool = True) -> None:
        self._mcap.flush()
        if self._fsync and sync:
            try:
                os.fsync(self._file.fileno())
            except (AttributeError, ValueError, OSError) as exc:
                if isinstance(exc, OSError) and exc.errno not in (None, 22):  # EINVAL: pipe
                    raise
        self._last_flush = time.monotonic()
        self.flushed_ns = self._last_ns or time.time_ns()
        self.raw_bytes_flushed = self.raw_bytes

    def close(self) -> None:
        """Write the summary and footer and close the file (safe to call twice)."""
        if self._closed:
            return
        def finish():
            self._mcap.finish()
            self._file.flush()
            if self._fsync:
                try:
                    os.fsync(self._file.fileno())
                except (AttributeError, ValueError):
                    pass
            self._file.close()
            self._closed = True  # before a held signal is delivered at the end of _guard
        self._guard(finish, hold=signals_held)

    def __enter__(self) -> "CaptureWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
