"""Rewrite a capture that was killed, cut or damaged as a closed MCAP file.

What `rfv.capture.read_capture` recovers (every intact chunk: raw bytes, decoded messages,
link events, schemas, channels, the recording metadata) is written again with a summary,
chunk and message indexes and a footer, so tools that need them (the official `mcap` reader's
make_reader, Foxglove Studio's indexed loading) open the file. Messages keep their log and
publish times and their order (log time; at equal times raw bytes before what was decoded from
them, as the recorder writes them); their per-channel sequence numbers are renumbered.
"""

from __future__ import annotations

from mcap.writer import CompressionType, Writer

from rfv.capture import topics
from rfv.capture.reader import Capture, read_capture


def repair(src: str, dst: str, chunk_size: int = 512 * 1024) -> Capture:
    """Read `src` and write what it holds to `dst` (a new, closed MCAP); returns the capture
    as read (its state and damage say what was lost)."""
    cap = read_capture(src, keep=(topics.TELEMETRY,))  # every other topic is always kept
    with open(dst, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        w.start(profile=topics.PROFILE, library=cap.library or "rfv repair")
        schema_ids = {0: 0}
        for sid in sorted(cap.schemas):
            sc = cap.schemas[sid]
            schema_ids[sid] = w.register_schema(sc.name, sc.encoding, sc.data)
        channel_ids = {}
        for topic, ch in sorted(cap.channels.items(), key=lambda kv: kv[1].id):
            channel_ids[topic] = w.register_channel(ch.topic, ch.message_encoding,
                                                    schema_ids.get(ch.schema_id, 0), dict(ch.metadata))
        if cap.metadata:
            w.add_metadata(topics.METADATA_NAME, cap.metadata)
        events = []  # (log_ns, rank, order, channel id, publish_ns, data)
        raw = cap.raw
        ends = list(raw.starts[1:]) + [len(raw.data)]
        rid = channel_ids[topics.RAW]
        for i, (t, a, b) in enumerate(zip(raw.t_ns.tolist(), raw.starts.tolist(), ends)):
            events.append((t, 0, i, rid, t, raw.data[a:int(b)]))
        for topic, msgs in cap.messages.items():
            cid = channel_ids[topic]
            for i, (log_ns, pub_ns, data) in enumerate(msgs):
                events.append((log_ns, 1, i, cid, pub_ns, data))
        events.sort(key=lambda e: e[:3])
        seq: dict[int, int] = {}
        for log_ns, _, _, cid, pub_ns, data in events:
            n = seq.get(cid, 0)
            seq[cid] = n + 1
            w.add_message(cid, log_time=log_ns, data=bytes(data), publish_time=pub_ns, sequence=n)
        w.finish()
    return cap

