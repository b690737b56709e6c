"""Vectorised decoder for whole captures (numpy): the same frames and counters as stream.py.

    result = decode_bytes(data)      # plain stream or XBee API, detected as the stream decoder does
    result.telemetry                 # structured array, columns table.TELEMETRY_COLUMNS
    result.status, result.other      # lists of dicts (Status; Ack, Config, Command frames)
    result.frames, .crc_failures, .seq_gaps, .bytes_discarded, .restarts, .mode

Method (plain bytes; API input is first unwrapped to its RF byte stream, also vectorised):
1. candidate positions: every sync byte whose (len, msg_id) names a known message and whose
   frame fits in the data;
2. CRC-16/CCITT-FALSE of all candidates of one message at once, one byte column at a time
   with the 256-entry table (crc = (crc << 8) ^ T[(crc >> 8) ^ byte]);
3. the stream decoder's greedy rule (take the first valid frame, continue after it) applied
   vectorised: valid frames that overlap nothing are taken as they are; only clusters of
   overlapping valid frames (only possible in corrupted data) go through a short loop;
4. CRC failures are the failed candidates not inside a taken frame (the stream decoder never
   looks at those), seq gaps come from the taken frames' sequence numbers, except the step
   into a board restart (stream.py's rules: a Telemetry frame flagged streaming_restarted that
   is not the first Telemetry frame), which is counted in `restarts` instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rfv.protocol import batch as batch_codec
from rfv.protocol import generated as g
from rfv.protocol import xbee
from rfv.protocol.payload import NP_TYPES as _NP_TYPES
from rfv.protocol.payload import payload_dtype  # noqa: F401 (part of this module's interface)
from rfv.protocol.crc import CRC_TABLE
from rfv.arrays import distinct
from rfv.protocol.stream import _BATCH_FLAGS_OFFSET, DETECT_WINDOW, RESTART_MASK, index_went_back
from rfv.protocol.table import telemetry_table

_SIZE_BY_ID = np.full(256, -1, dtype=np.int16)  # fixed-size messages
_BATCH = np.zeros(256, dtype=bool)  # batch messages (variable length)
_MIN_LEN = np.zeros(256, dtype=np.int16)
_MAX_LEN = np.zeros(256, dtype=np.int16)
for _m in g.MESSAGES.values():
    if _m.batch is None:
        _SIZE_BY_ID[_m.id] = _m.payload_size
    else:
        _BATCH[_m.id] = True
        _MIN_LEN[_m.id], _MAX_LEN[_m.id] = _m.min_payload, _m.max_payload
_TEL = g.MESSAGES["Telemetry"]



@dataclass
class DecodeResult:
    telemetry: np.ndarray
    status: list = field(default_factory=list)  # dicts: seq, offset and the Status fields (SI)
    other: list = field(default_factory=list)  # dicts: name, seq, offset and the fields (SI)
    frames: int = 0
    crc_failures: int = 0
    seq_gaps: int = 0
    bytes_discarded: int = 0
    mode: str = "plain"
    api_frames: int = 0
    telemetry_offsets: np.ndarray | None = None  # input offset of the frame of each telemetry row
    ids: np.ndarray | None = None  # msg_id of every frame taken, in order
    seqs: np.ndarray | None = None  # seq of every frame taken, in order
    restarts: int = 0  # board restarts (stream.py's rule)
    telemetry_ends: np.ndarray | None = None  # input offset of the last byte of each row's frame
    samples_lost: int = 0  # telemetry samples lost in resolved gaps (table column `lost`)
    unresolved_gaps: int = 0  # gaps whose length could not be resolved (column `unresolved`)
    batch_frames: int = 0  # TelemetryBatch frames (their samples are rows of `telemetry`)
    frames_lost: int = 0  # seq_gaps plus the whole turns of seq the timeline found in gaps


def greedy_select(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Indices of the frames the stream decoder would take: `start` sorted ascending; take the
    first, then the first starting at or after the taken one's end, and so on."""
    n = start.size
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if n == 1 or np.all(start[1:] >= end[:-1]):
        return np.arange(n)
    # clusters of overlapping frames: a new cluster starts where start >= every earlier end
    reach = np.maximum.accumulate(end)
    new = np.ones(n, dtype=bool)
    new[1:] = start[1:] >= reach[:-1]
    cid = np.cumsum(new) - 1
    sizes = np.bincount(cid)
    keep = new & (sizes[cid] == 1)  # singletons: taken as they are
    firsts = np.flatnonzero(new)
    for c in np.flatnonzero(sizes > 1):
        lo = firsts[c]
        hi = lo + sizes[c]
        cur = -1
        for k in range(lo, hi):  # only overlapping clusters (corrupted data) get here
            if start[k] >= cur:
                keep[k] = True
                cur = end[k]
    return np.flatnonzero(keep)


def _columns(a: np.ndarray, starts: np.ndarray, size: int) -> list[np.ndarray]:
    """Bytes 1 .. size + 5 of the frames at `starts` (len, msg_id, seq, payload, crc), one
    array per byte position: column gathers are far cheaper than a 2-D fancy index."""
    return [a.take(starts + k) for k in range(1, size + g.FRAME_OVERHEAD)]


def _crc_ok(cols: list[np.ndarray], size: int) -> np.ndarray:
    """CRC check of the frames whose byte columns are `cols` (payload `size`)."""
    crc = np.full(cols[0].size, 0xFFFF, dtype=np.uint16)
    hi = np.empty_like(crc)
    tmp = np.empty_like(crc)
    for k in range(size + 3):  # len, msg_id, seq, payload
        np.right_shift(crc, 8, out=hi)
        np.bitwise_xor(hi, cols[k], out=hi)
        np.take(CRC_TABLE, hi, out=tmp)
        np.left_shift(crc, 8, out=crc)
        np.bitwise_xor(crc, tmp, out=crc)
    want = cols[size + 3].astype(np.uint16)
    want |= cols[size + 4].astype(np.uint16) << 8
    return crc == want


def _fields(cols: list[np.ndarray], spec: g.MessageSpec) -> dict[str, np.ndarray]:
    """The raw field values (numpy, wire types) from a message's byte columns."""
    out = {}
    for f in spec.fields:
        b = cols[3 + f.offset: 3 + f.offset + f.size]
        if f.size == 1:
            v = b[0]
        else:
            ut = np.uint16 if f.size == 2 else np.uint32
            v = b[0].astype(ut)
            for j in range(1, f.size):
                v |= b[j].astype(ut) << (8 * j)
        out[f.name] = v.view(np.dtype(_NP_TYPES[f.type]).newbyteorder("="))
    return out


_BLOCK = 32768  # candidates checked at a time: the byte columns stay in cache


def _check_group(a: np.ndarray, starts: np.ndarray, spec: g.MessageSpec, size: int | None = None):
    """(CRC ok per frame, raw field arrays) for candidate frames of one message (payload
    `size`, default the message's fixed size; batch messages: their header fields)."""
    size = spec.payload_size if size is None else size
    ok = np.empty(starts.size, dtype=bool)
    raw = {f.name: np.empty(starts.size, _NP_TYPES[f.type]) for f in spec.fields}
    for lo in range(0, starts.size, _BLOCK):
        hi = min(starts.size, lo + _BLOCK)
        cols = _columns(a, starts[lo:hi], size)
        ok[lo:hi] = _crc_ok(cols, size)
        for name, v in _fields(cols, spec).items():
            raw[name][lo:hi] = v
    return ok, raw


@dataclass
class Scan:
    starts: np.ndarray  # positions of the frames taken, ascending
    ids: np.ndarray  # their msg_id
    crc_failures: int
    fields: dict  # msg_id -> raw field arrays of that message's frames taken (in order)


def scan_plain(a: np.ndarray) -> Scan:
    """The frames the stream decoder takes from the plain byte stream `a` (uint8)."""
    n = a.size
    empty = np.zeros(0, np.int64)
    if n < g.FRAME_OVERHEAD:
        zero = {f.name: np.zeros(0, _NP_TYPES[f.type]) for f in _TEL.fields}
        return Scan(empty, np.zeros(0, np.uint8), 0, {_TEL.id: zero})
    cand = np.flatnonzero(a[: n - g.HEADER_SIZE + 1] == g.SYNC)
    mid = a.take(cand + 2)
    ln = a.take(cand + 1)
    size = _SIZE_BY_ID[mid]
    var = _BATCH[mid]
    ok = (size == ln) | (var & (ln >= _MIN_LEN[mid]) & (ln <= _MAX_LEN[mid]))
    cand, mid, size = cand[ok], mid[ok], np.where(var[ok], ln[ok], size[ok]).astype(np.int64)
    ok = cand + size + g.FRAME_OVERHEAD <= n
    if _BATCH[mid].any():  # batch candidates: as long as their header and descriptor say
        for bid in distinct(mid[_BATCH[mid] & ok]):
            sel = np.flatnonzero((mid == bid) & ok)
            ok[sel] = batch_codec.expected_payload_sizes(a, cand[sel] + 4, size[sel], int(bid)) == size[sel]
    if not ok.all():
        cand, mid, size = cand[ok], mid[ok], size[ok]
    valid = np.zeros(cand.size, dtype=bool)
    groups = {}
    for msg_id in distinct(mid):
        sel = np.flatnonzero(mid == msg_id) if (mid != msg_id).any() else np.arange(mid.size)
        spec = g.MESSAGES_BY_ID[int(msg_id)]
        if spec.batch is None:
            ok, raw = _check_group(a, cand[sel], spec)
        else:  # one CRC pass per payload length
            ok = np.zeros(sel.size, dtype=bool)
            raw = {f.name: np.zeros(sel.size, _NP_TYPES[f.type]) for f in spec.fields}
            for L in distinct(size[sel]):
                part = np.flatnonzero(size[sel] == L)
                ok_p, raw_p = _check_group(a, cand[sel[part]], spec, int(L))
                ok[part] = ok_p
                for name, v in raw_p.items():
                    raw[name][part] = v
        valid[sel] = ok
        groups[spec.id] = (sel, raw)
    vidx = np.flatnonzero(valid)
    vstart = cand[vidx]
    vend = vstart + size[vidx] + g.FRAME_OVERHEAD
    take = greedy_select(vstart, vend)
    if take.size != vidx.size:
        vidx, vstart, vend = vidx[take], vstart[take], vend[take]
    failed = cand[~valid]
    if failed.size and vstart.size:
        j = np.searchsorted(vstart, failed, side="right") - 1
        inside = (j >= 0) & (failed < vend[np.maximum(j, 0)])
        crc_failures = int(np.count_nonzero(~inside))
    else:
        crc_failures = int(failed.size)
    ids = mid[vidx]
    fields = {}
    for msg_id, (sel, raw) in groups.items():
        # rows (within this message's candidates) of the frames taken
        taken = vidx[ids == msg_id] if len(groups) > 1 else vidx
        if taken.size == sel.size:  # every candidate was taken (clean data)
            fields[msg_id] = raw
        else:
            rows = np.searchsorted(sel, taken)
            fields[msg_id] = {k: v[rows] for k, v in raw.items()}
    if _TEL.id not in fields:
        fields[_TEL.id] = {f.name: np.zeros(0, _NP_TYPES[f.type]) for f in _TEL.fields}
    return Scan(vstart, ids, crc_failures, fields)


def unescape_bulk(a: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """API mode 2 unescaping of a whole byte array: (unescaped bytes, input index of each
    unescaped byte, or None if nothing was escaped). An escape before a 0x7E is dropped alone
    (the 0x7E stays a frame start, as in the stream parser)."""
    esc = a == xbee.ESCAPE
    if not esc.any():
        return a, None
    idx = np.flatnonzero(esc)
    if np.any(np.diff(idx) == 1):  # runs of 0x7D (only in garbage): resolve them in order
        is_esc = np.zeros(a.size, dtype=bool)
        k = 0
        for i in idx:
            if i >= k:
                is_esc[i] = True
                k = i + 2
        idx = np.flatnonzero(is_esc)
    out = a.copy()
    nxt = idx[idx + 1 < a.size] + 1
    out[nxt[out[nxt] != xbee.START]] ^= 0x20
    keep = np.ones(a.size, dtype=bool)
    keep[idx] = False
    kept = np.flatnonzero(keep)
    return out[kept], kept


def unwrap_api(a: np.ndarray):
    """The RF byte stream inside the (unescaped) API frames of `a`, vectorised.

    Returns (rf, rf_starts, frame_offsets, n_frames, framing_bytes): the RF data of every valid
    receive frame, concatenated in order; rf_starts[k] is where receive frame k's data begins
    in rf and frame_offsets[k] its 0x7E position in `a`; n_frames counts every valid API frame
    and framing_bytes their bytes that are not RF data. Valid: a known frame type, a plausible
    length and a checksum that holds (running byte sums mod 256); overlapping candidates are
    resolved as the stream parser does (greedy_select)."""
    n = a.size
    pos = np.flatnonzero(a[: max(n - 4, 0)] == xbee.START)
    length = (a[pos + 1].astype(np.int64) << 8) | a[pos + 2]
    ftype = a[pos + 3]
    known = np.zeros(256, dtype=bool)
    known[list(xbee.KNOWN_TYPES)] = True
    ok = known[ftype] & (length >= 1) & (length <= xbee.MAX_FRAME_DATA) & (pos + 4 + length <= n)
    pos, length, ftype = pos[ok], length[ok], ftype[ok]
    csum = np.cumsum(a, dtype=np.uint8)  # running sum mod 256
    s_end = csum[pos + 3 + length]  # sum of a[: pos + 4 + length] (data + checksum)
    s_beg = csum[pos + 2]  # sum of a[: pos + 3]
    ok = (s_end - s_beg) == 0xFF
    pos, length, ftype = pos[ok], length[ok], ftype[ok]
    take = greedy_select(pos, pos + 4 + length)
    pos, length, ftype = pos[take], length[take], ftype[take]
    off = np.zeros(256, dtype=np.int64)
    isrx = np.zeros(256, dtype=bool)
    for t, o in xbee.RF_DATA_OFFSET.items():
        off[t] = o
        isrx[t] = True
    rx = isrx[ftype]
    framing = int(np.sum(length + 4)) - int(np.sum(length[rx] - off[ftype[rx]]))
    d0 = pos[rx] + 3 + off[ftype[rx]]
    dl = length[rx] - off[ftype[rx]]
    nz = dl > 0
    d0, dl, offs = d0[nz], dl[nz], pos[rx][nz]
    total = int(dl.sum())
    rf_starts = np.zeros(dl.size, dtype=np.int64)
    if dl.size:
        rf_starts[1:] = np.cumsum(dl)[:-1]
    idx = np.arange(total, dtype=np.int64) + np.repeat(d0 - rf_starts, dl)
    return a[idx], rf_starts, offs, int(pos.size), framing


def _physical_list(f: g.FieldSpec, raw: np.ndarray) -> list:
    """Physical values as Python numbers, exactly as codec.physical gives them."""
    if f.type == "f32":
        return raw.astype(np.float64).tolist()
    if f.scale is None:
        return raw.tolist()
    return (raw.astype(np.float64) * f.scale).tolist()


def detect_mode(data: bytes) -> str:
    """'api' or 'plain' as the stream decoder's automatic detection decides on this data."""
    trial = xbee.ApiFrameParser()
    head = bytes(data[:DETECT_WINDOW])
    if any(f.rf_data is not None for f in trial.feed(head)):
        return "api"
    if len(data) < DETECT_WINDOW and any(f.rf_data is not None for f in trial.finish()):
        return "api"
    return "plain"


def _escaping(data: bytes) -> bool:
    """True if API data reads better as escaped (AP=2): more valid frames over the whole data."""
    a = np.frombuffer(data, dtype=np.uint8)
    if not np.any(a == xbee.ESCAPE):
        return False
    return unwrap_api(unescape_bulk(a)[0])[3] > unwrap_api(a)[3]


def decode_bytes(data: bytes, mode: str = "auto", host_time=None) -> DecodeResult:
    """Decode a whole capture; `mode` "auto", "plain", "api", "api_escaped" or "api_unescaped".
    `host_time`: a function from input offsets (int64 array) to the host receive time [s] of
    those bytes (captures have it); it lets the table resolve long gaps (rfv.protocol.timeline)."""
    a_in = np.frombuffer(bytes(data) if not isinstance(data, (bytes, bytearray)) else data,
                         dtype=np.uint8)
    if mode == "auto":
        mode = detect_mode(data)
    api_frames = 0
    if mode == "plain":
        a = a_in
        framing = 0
        rf_starts = offs = None
    else:
        escaped = {"api": None, "api_escaped": True, "api_unescaped": False}[mode]
        if escaped is None:
            escaped = _escaping(data)
        src, kept = unescape_bulk(a_in) if escaped else (a_in, None)
        a, rf_starts, offs, api_frames, framing = unwrap_api(src)
        if kept is not None:
            offs = kept[offs]  # back to input offsets
        framing += a_in.size - src.size  # escape bytes
        mode = "api"
    scan = scan_plain(a)
    starts, ids, crc_failures = scan.starts, scan.ids, scan.crc_failures
    sizes = a.take(starts + 1).astype(np.int64) + g.FRAME_OVERHEAD
    seqs = a.take(starts + 3)
    tel = ids == _TEL.id
    carrying = tel | _BATCH[ids]  # frames that carry telemetry samples
    flags = np.zeros(ids.size, dtype=np.uint8)
    flags[tel] = np.asarray(scan.fields[_TEL.id]["flags"])
    for bid, off in _BATCH_FLAGS_OFFSET.items():
        sel = ids == bid
        if sel.any():
            flags[sel] = a.take(starts[sel] + g.HEADER_SIZE + off)
    restart_rows = (flags[carrying] & RESTART_MASK) != 0
    restart_rows[:1] = False  # the first telemetry-carrying frame starts the first segment
    restart_at = np.flatnonzero(carrying)[restart_rows]  # frame indices (> 0: never the first)
    batch_at = np.flatnonzero(_BATCH[ids])
    if batch_at.size > 1:  # stream.index_went_back: a batch's first index behind the previous one's
        p0 = starts[batch_at] + g.HEADER_SIZE
        first_index = sum(a.take(p0 + b).astype(np.int64) << (8 * b) for b in range(4))
        back = index_went_back(first_index[:-1], first_index[1:])
        restart_at = np.union1d(restart_at, batch_at[1:][back])
    if seqs.size > 1:
        steps = (np.diff(seqs.astype(np.int64)) - 1) & 0xFF
        steps[restart_at - 1] = 0  # the step into a restart is not a loss
        gaps = int(np.sum(steps))
    else:
        gaps = 0
    if rf_starts is None:
        in_off = starts
    else:
        k = np.searchsorted(rf_starts, starts, side="right") - 1
        in_off = offs[np.maximum(k, 0)] if starts.size else starts

    table, row_frames = _table(a, starts, ids, seqs, scan, in_off, sizes, host_time)

    status, other = [], []
    for msg_id, raw in scan.fields.items():
        if msg_id == _TEL.id or _BATCH[msg_id]:
            continue
        spec = g.MESSAGES_BY_ID[msg_id]
        where = np.flatnonzero(ids == msg_id)
        cols = [(f.name, _physical_list(f, raw[f.name])) for f in spec.fields]
        for r, k in enumerate(where.tolist()):
            row = {"seq": int(seqs[k]), "offset": int(in_off[k])}
            row.update((name, col[r]) for name, col in cols)
            if spec.name == "Status":
                status.append(row)
            else:
                other.append((k, {"name": spec.name, **row}))
    other = [o for _, o in sorted(other, key=lambda ko: ko[0])]
    return DecodeResult(
        telemetry=table, status=status, other=other, frames=int(starts.size),
        crc_failures=crc_failures, seq_gaps=gaps,
        bytes_discarded=int(a.size - sizes.sum()) + (a_in.size - a.size - framing),
        mode=mode, api_frames=api_frames, telemetry_offsets=in_off[row_frames], ids=ids, seqs=seqs,
        restarts=int(restart_at.size), telemetry_ends=(in_off + sizes - 1)[row_frames],
        samples_lost=int(table["lost"][table["lost"] > 0].sum()),
        unresolved_gaps=int(table["unresolved"].sum()), batch_frames=int(_BATCH[ids].sum()),
        frames_lost=gaps + _seq_turns(table, seqs[row_frames]))


def _seq_turns(table: np.ndarray, seq8: np.ndarray) -> int:
    """Frames the 8-bit seq alone cannot show: over each step between telemetry rows of one boot
    segment, the resolved seq step minus the shortest one the wire values allow."""
    if len(table) < 2:
        return 0
    step = np.diff(table["seq"])
    short = (np.diff(seq8.astype(np.int64)) - 1) % 256 + 1
    keep = (np.diff(table["boot"]) == 0) & (step > 0) & (table["unresolved"][1:] == 0)
    return int(np.sum((step - short)[keep & (step > short)]))

def _table(a, starts, ids, seqs, scan, in_off, sizes, host_time):
    """(telemetry table, frame number of each row) from the Telemetry and batch frames taken."""
    tel = ids == _TEL.id
    if not _BATCH[ids].any():
        th = None
        if host_time is not None:
            th = host_time((in_off + sizes - 1)[tel])
        return telemetry_table(scan.fields[_TEL.id], seqs[tel], t_host=th), np.flatnonzero(tel)
    carrying = np.flatnonzero(tel | _BATCH[ids])
    counts = np.ones(carrying.size, dtype=np.int64)
    decoded = {}  # batch id -> (frame numbers, DecodedBatches of those frames), all at once
    for bid in distinct(ids[_BATCH[ids]]):
        where = np.flatnonzero(ids == bid)
        decoded[int(bid)] = (where, batch_codec.decode_batches(a, starts[where] + g.HEADER_SIZE, int(bid)))
        counts[np.searchsorted(carrying, where)] = decoded[int(bid)][1].count
    n = int(counts.sum())
    row_frames = np.repeat(carrying, counts)
    raw = {f.name: np.empty(n, dtype=np.int64) for f in _TEL.fields}
    wide = np.full(n, -1, dtype=np.int64)
    index = np.full(n, -1, dtype=np.int64)
    dec = np.ones(n, dtype=np.int64)
    first = np.ones(n, dtype=bool)
    is_tel = ids[row_frames] == _TEL.id
    tel_raw = scan.fields[_TEL.id]
    for f in _TEL.fields:
        raw[f.name][is_tel] = tel_raw[f.name]
    pos = np.concatenate(([0], np.cumsum(counts)[:-1]))
    for where, b in decoded.values():  # the rows of these frames' samples, in order
        lo = pos[np.searchsorted(carrying, where)]
        rows = np.repeat(lo, b.count) + (np.arange(int(b.count.sum())) - np.repeat(np.cumsum(b.count) - b.count, b.count))
        for f in _TEL.fields:
            raw[f.name][rows] = b.raw[f.name]
        wide[rows] = b.time % (1 << 32)
        index[rows] = b.index % (1 << 32)
        dec[rows] = np.repeat(b.decimation, b.count)
        notfirst = np.ones(rows.size, dtype=bool)
        notfirst[np.cumsum(b.count) - b.count] = False
        first[rows[notfirst]] = False
    th = host_time((in_off + sizes - 1)[row_frames]) if host_time is not None else None
    table = telemetry_table(raw, seqs[row_frames], wide=wide, index=index, decimation=dec,
                            first=first, t_host=th)
    return table, row_frames
