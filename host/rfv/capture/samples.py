"""Decoded messages as JSON for the capture's json channels (Foxglove, PlotJuggler).

The JSON Schemas are derived from the protocol definition (field names, SI units, docs):
one object per message, every field a number in SI units, Telemetry flag bits spelled out
as 0/1 numbers next to the raw `flags` byte so that plotting tools can plot them.
"""

from __future__ import annotations

import json

from rfv.transport.events import LinkEvent

_spec_cache: dict | None = None


def message_specs() -> dict:
    """{message name: {"doc", "fields": [(name, unit, doc, is_integer)], "bits": [...]}}
    for the board-to-host messages, from the protocol package."""
    global _spec_cache
    if _spec_cache is None:
        from rfv.capture import _protocol_view
        _spec_cache = _protocol_view.board_to_host_specs()
    return _spec_cache


def json_channels() -> list[tuple[str, str, bytes]]:
    """[(topic, schema name, JSON Schema bytes)] of every JSON channel, /rfv/link first: what a
    capture records (CaptureWriter) and what the Foxglove server advertises, byte for byte."""
    from rfv.capture import topics

    def encoded(schema: dict) -> bytes:
        return json.dumps(schema, indent=1).encode()

    out = [(topics.LINK, topics.LINK_SCHEMA["title"], encoded(topics.LINK_SCHEMA))]
    for name, schema in json_schemas().items():
        out.append((topics.topic_for(name), schema["title"], encoded(schema)))
    return out


def json_schemas() -> dict[str, dict]:
    """{message name: JSON Schema (draft 2020-12) of its JSON samples}.

    Telemetry samples are rows of the decoded telemetry table (rfv.protocol.table: angles and
    t_board unwrapped, seq unwrapped, one 0/1 column per flag bit); the other messages are
    their decoded fields plus seq.
    """
    from rfv.protocol.columns import TELEMETRY_COLUMNS, UNITS, column_kind

    out = {}
    for name, spec in message_specs().items():
        props = {"seq": {"type": "integer", "description": "frame sequence number"}}
        if name == "Telemetry":
            docs = {f[0]: f[2] for f in spec["fields"]}
            for col in TELEMETRY_COLUMNS:
                kind = column_kind(col)
                doc = docs.get(col, f"flag bit {col} of flags (0/1)" if col in spec["bits"]
                               else "sequence number, unwrapped" if col == "seq" else col)
                unit = UNITS.get(col, "")
                props[col] = {"type": "number" if kind == "f" else "integer",
                              "description": f"{doc} [{unit}]" if unit else doc}
        else:
            for fname, unit, doc, is_int in spec["fields"]:
                text = f"{doc} [{unit}]" if unit else doc
                props[fname] = {"type": "integer" if is_int else "number", "description": text}
        out[name] = {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": f"rfv.{name}",
            "description": spec["doc"],
            "type": "object",
            "properties": props,
            "required": list(props),
        }
    return out


def protocol_metadata() -> dict[str, str]:
    from rfv.capture import _protocol_view
    return {"protocol_version": str(_protocol_view.protocol_version())}


class SampleEncoder:
    """Turns batches of decoded frames into JSON message bytes with a board-clock publish time.

    publish time (ns) = host receive time of the first telemetry frame after each (re)open
    + (t_board - t_board of that frame); re-anchored whenever it drifts more than 1 s from
    the receive time (a board reset, a long gap).
    """

    def __init__(self) -> None:
        self._anchor: tuple[int, float] | None = None
        self._acc = None  # the TelemetryAccumulator (numpy), made for the first telemetry

    def link_event(self, event: LinkEvent) -> None:
        if event.kind in ("opened", "reopened"):
            self._anchor = None

    @staticmethod
    def carries_telemetry(frames) -> bool:
        """True if `frames` hold a Telemetry frame or a batch of samples."""
        return any(fr.name == "Telemetry" or fr.batch is not None for fr in frames)

    @property
    def prepared(self) -> bool:
        """True once the telemetry accumulator exists (prepare)."""
        return self._acc is not None

    def prepare(self) -> None:
        """Make the telemetry accumulator (the first time: imports the table code and numpy,
        about 0.07 s). CaptureWriter calls it with SIGINT and SIGTERM held: an import cut
        short by KeyboardInterrupt would leave numpy half made for the rest of the process."""
        if self._acc is None:
            from rfv.capture.stream_table import TelemetryAccumulator

            self._acc = TelemetryAccumulator()

    def telemetry_rows(self, frames, t_host_s: float | None = None):
        """Table rows of the telemetry rows in `frames` (Telemetry frames, batch samples;
        continuous across calls); t_host_s: their host receive time [s]."""
        self.prepare()
        return self._acc.feed(frames, t_host_s)

    def encode(self, frames, t_ns: int, table=None) -> list[tuple[str, bytes, int]]:
        """[(message name, JSON bytes, publish_ns)] for `frames` completed at host time
        `t_ns`; `table`: their telemetry rows if already computed (telemetry_rows)."""
        if table is None and self.carries_telemetry(frames):
            table = self.telemetry_rows(frames, t_ns * 1e-9)
        out = []
        names = table.dtype.names if table is not None else ()
        k = 0
        for fr in frames:
            if fr.name == "Telemetry" or fr.batch is not None:
                # one Telemetry sample per table row (a batch frame carries several)
                for _ in range(1 if fr.batch is None else fr.batch.count):
                    row = table[k]
                    k += 1
                    obj = {c: row[c].item() for c in names}
                    t_board = obj["t_board"]
                    if self._anchor is None:
                        self._anchor = (t_ns, t_board)
                    publish_ns = self._anchor[0] + int(round((t_board - self._anchor[1]) * 1e9))
                    if abs(publish_ns - t_ns) > 1_000_000_000:
                        self._anchor = (t_ns, t_board)
                        publish_ns = t_ns
                    out.append(("Telemetry", json.dumps(obj, separators=(",", ":")).encode(), publish_ns))
                continue
            else:
                obj = {"seq": fr.seq}
                obj.update({k2: (int(v) if isinstance(v, int) else v)
                            for k2, v in fr.fields.items()})
                publish_ns = t_ns
            out.append((fr.name, json.dumps(obj, separators=(",", ":")).encode(), publish_ns))
        return out
