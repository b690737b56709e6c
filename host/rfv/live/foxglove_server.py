"""Serve the decoded link live to Foxglove over its WebSocket protocol (the official
`foxglove-sdk` package), with the channels and JSON schemas of an rfv capture.

`FoxgloveSink` takes what a `rfv.capture.CaptureWriter` takes (``write_raw``,
``write_frames``, ``telemetry_rows``, ``write_event``), so the live window's reader and the
bridge loop feed it the same way they record:

/rfv/telemetry, /rfv/status, /rfv/ack, /rfv/config, /rfv/link
    message encoding "json", schema encoding "jsonschema", schemas and JSON objects exactly
    as in a capture (rfv.capture.samples, rfv.capture.topics): a Foxglove layout made for
    the recordings shows the live vehicle. The message timestamp (log time) is the capture's
    publish time: the board time t_board placed on the host clock, so the 2 ms samples are
    evenly spaced in Foxglove's plots whatever the USB and radio batching did.

The raw bytes (/rfv/raw) are not served: they are for decoding again, not for looking at.
The server listens on the loopback address unless told otherwise (no authentication).
"""

from __future__ import annotations


from rfv.capture import topics
from rfv.errors import RfvError
from rfv.transport.events import LinkEvent

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
INSTALL = "pip install 'rfv[live]' (or bash scripts/setup.sh)"


def listen_address(text: str | None) -> tuple[str, int]:
    """HOST:PORT, :PORT, PORT or HOST -> (host, port); missing parts take the defaults
    (127.0.0.1:8765). Port 0 lets the system choose one."""
    if text is None or text == "":
        return DEFAULT_HOST, DEFAULT_PORT
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = (text, "") if not text.isdigit() else ("", text)
    host = host.strip("[]") or DEFAULT_HOST
    try:
        number = int(port) if port else DEFAULT_PORT
    except ValueError:
        raise RfvError(f"Foxglove address {text!r}: port must be a number (HOST:PORT)") from None
    if not 0 <= number <= 65535:
        raise RfvError(f"Foxglove address {text!r}: port {number} is outside 0..65535")
    return host, number


class FoxgloveSink:
    """A Foxglove WebSocket server on (host, port) publishing the capture's decoded channels."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, name: str = "rfv"):
        try:
            import foxglove
        except ImportError:
            raise RfvError(f"serving Foxglove needs the foxglove-sdk package: {INSTALL}") from None
        from rfv.capture import samples

        self._encoder = samples.SampleEncoder()
        self._context = foxglove.Context()
        self._channels = {}
        for topic, schema_name, schema in samples.json_channels():  # the capture's channels
            self._channels[topic] = foxglove.Channel(
                topic, schema=foxglove.Schema(name=schema_name, encoding="jsonschema", data=schema),
                message_encoding="json", context=self._context)
        try:
            self.server = foxglove.start_server(name=name, host=host, port=port, context=self._context)
        except Exception as exc:  # the SDK raises its own error type for a port in use
            raise RfvError(f"cannot serve Foxglove on {host}:{port}: {exc}") from None
        self.host = host
        self.port = int(self.server.port)
        self.messages = 0
        self._closed = False

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    # -- the CaptureWriter interface ------------------------------------------------------
    def telemetry_rows(self, frames, t_host_s: float | None = None):
        """Table rows of the telemetry in `frames`; t_host_s: their host receive time [s]."""
        return self._encoder.telemetry_rows(frames, t_host_s)

    def write_raw(self, t_ns: int, data: bytes) -> None:
        """Raw bytes are not served (see the module docstring)."""

    def write_frames(self, t_ns: int, frames, table=None) -> None:
        if self._closed or not frames:
            return
        for msg_name, data, publish_ns in self._encoder.encode(frames, t_ns, table):
            channel = self._channels.get(topics.topic_for(msg_name))
            if channel is not None:  # host-to-board frames have no channel
                channel.log(data, log_time=publish_ns)
                self.messages += 1

    def write_event(self, event: LinkEvent) -> None:
        if self._closed:
            return
        self._encoder.link_event(event)
        self._channels[topics.LINK].log(event.to_json(), log_time=event.t_ns)
        self.messages += 1

    def maybe_flush(self) -> None:
        """Nothing is buffered: messages go out as they are logged."""

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.server.stop()


class Fanout:
    """Several sinks with the CaptureWriter interface fed as one (record and serve)."""

    def __init__(self, *sinks):
        self.sinks = [s for s in sinks if s is not None]

    def telemetry_rows(self, frames, t_host_s: float | None = None):
        return self.sinks[0].telemetry_rows(frames, t_host_s)

    def write_raw(self, t_ns: int, data: bytes) -> None:
        for s in self.sinks:
            s.write_raw(t_ns, data)

    def write_frames(self, t_ns: int, frames, table=None) -> None:
        if table is None:
            table = self.telemetry_rows(frames, t_ns * 1e-9)
        for s in self.sinks:
            s.write_frames(t_ns, frames, table)

    def write_event(self, event: LinkEvent) -> None:
        for s in self.sinks:
            s.write_event(event)

    def maybe_flush(self) -> None:
        for s in self.sinks:
            s.maybe_flush()
