"""Batch messages (TelemetryBatch): consecutive samples of a fixed message under one header.

The coding (docs/protocol.md, "TelemetryBatch coding"; the C++ twin is protocol/cpp/rfv_batch.hpp,
byte for byte):

    header     the batch message's fields: first_index u32, t_first u32 (the wide board time of
               the first sample), count u8, decimation u8 (sample i has index first_index + i k)
    descriptor per sample field, LSB first: the time field a 4-bit width code; every other
               field a predictor bit (0: previous sample, 1: linear extrapolation) then a 4-bit
               width code (0..14 bits; 15 means 16 bits); padded to whole bytes
    first      the first sample's payload without its time field (exact wire values)
    residuals  for samples 1 .. count-1, sample-major, field by field: the zigzag-coded
               prediction residual in its field's width, LSB first; padded to whole bytes

The time field is predicted one decimation step on (k x time_step wire units) from the previous
sample's wide time; its residual must lie in [-32768, 32767]. Every other field is predicted in
its wire type's modular arithmetic, so any value is representable: the coding is lossless.

`BatchEncoder` mirrors the C++ encoder's decisions exactly (when a sample no longer fits, the
predictor and width choices), so both give the same bytes for the same samples.

numpy is imported by the functions that return arrays (decode_batch and the many-frame forms),
not with the module: the frame search (stream.py) and the encoder need only the layout.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from rfv.protocol import codec
from rfv.protocol import generated as g
from rfv.protocol import payload as _payload

if TYPE_CHECKING:  # annotations only: numpy is imported where arrays are made
    import numpy as np

WIDTH_CODE_BITS = 4
WIDE_CODE = 15  # width code meaning 16 bits
TIME_SPAN = 1 << 32


def coded_width(z_max: int) -> int:
    """The width (bits) a field with largest zigzag value `z_max` is sent with."""
    w = int(z_max).bit_length()
    return w if w <= 14 else 16


def width_code(width: int) -> int:
    return width if width <= 14 else WIDE_CODE


def code_width(code: int) -> int:
    return code if code <= 14 else 16


def zigzag(r: int) -> int:
    return (r << 1) if r >= 0 else ((-r) << 1) - 1


def unzigzag(z: int) -> int:
    return (z >> 1) if not z & 1 else -((z + 1) >> 1)


def _signed(r: int, span: int) -> int:
    r %= span
    return r - span if r >= span // 2 else r


@dataclass(frozen=True)
class Layout:
    """The batch layout of a batch message, from the generated specs."""

    spec: g.MessageSpec
    sample: g.MessageSpec
    time_index: int
    time_step: int
    max_samples: int

    @property
    def header_size(self) -> int:
        return self.spec.payload_size

    @property
    def descriptor_size(self) -> int:
        return self.spec.batch.descriptor_size

    @property
    def first_size(self) -> int:
        return self.spec.batch.first_size

    @property
    def fields(self) -> tuple[g.FieldSpec, ...]:
        return self.sample.fields


def layout(name_or_id: str | int = "TelemetryBatch") -> Layout:
    spec = codec.message(name_or_id)
    if spec.batch is None:
        raise codec.CodecError(f"{spec.name} is not a batch message")
    b = spec.batch
    sample = g.MESSAGES[b.sample]
    ti = next(i for i, f in enumerate(sample.fields) if f.name == b.time_field)
    return Layout(spec, sample, ti, b.time_step, b.max_samples)


class BitWriter:
    def __init__(self) -> None:
        self.acc = 0
        self.n = 0

    def put(self, value: int, width: int) -> None:
        self.acc |= (value & ((1 << width) - 1)) << self.n
        self.n += width

    def bytes(self) -> bytes:
        return self.acc.to_bytes((self.n + 7) // 8, "little")


class BatchEncoder:
    """Collects samples into one batch frame (the C++ rfv::proto::BatchEncoder, same decisions).

        enc = BatchEncoder(budget=100)        # frame bytes at most (sync .. CRC)
        if not enc.add(sample, index):        # sample: the sample message's physical fields
            frame = enc.finish(seq); enc.add(sample, index)
    """

    def __init__(self, budget: int = g.MAX_PAYLOAD + g.FRAME_OVERHEAD,
                 name: str = "TelemetryBatch") -> None:
        self.layout = layout(name)
        self.set_budget(budget)
        self.clear()

    def set_budget(self, budget: int) -> None:
        """Frame bytes a batch may take; a one-sample batch is always allowed."""
        lo = self.layout.spec.min_payload + g.FRAME_OVERHEAD
        self.budget = max(lo, min(int(budget), g.MAX_PAYLOAD + g.FRAME_OVERHEAD))

    def clear(self) -> None:
        self.u: list[list[int]] = []  # wire values, unsigned (time field: wide time)
        self.first_payload = b""
        self.first_index = 0
        self.decimation = 1
        n = len(self.layout.fields)
        self.zmax = [[0, 0] for _ in range(n)]  # per field: largest zigzag residual per predictor
        self.saturated = False  # of the last sample added

    @property
    def count(self) -> int:
        return len(self.u)

    def _widths(self, zmax) -> tuple[list[int], list[int]]:
        """(predictor, width) per field for the residual maxima `zmax`."""
        pred, width = [], []
        for i, (z0, z1) in enumerate(zmax):
            w0, w1 = coded_width(z0), coded_width(z1)
            use_linear = i != self.layout.time_index and w1 < w0
            pred.append(1 if use_linear else 0)
            width.append(w1 if use_linear else w0)
        return pred, width

    def _payload_size(self, count: int, zmax) -> int:
        lay = self.layout
        bits = (count - 1) * sum(self._widths(zmax)[1])
        return lay.header_size + lay.descriptor_size + lay.first_size + (bits + 7) // 8

    def frame_size(self) -> int:
        """Frame bytes finish() would write now (0 if empty)."""
        return self._payload_size(self.count, self.zmax) + g.FRAME_OVERHEAD if self.u else 0

    def add(self, sample: dict, index: int, decimation: int = 1) -> bool:
        """Appends one sample (physical values of the sample message's fields) with its sample
        index; False (nothing appended) if the batch is full for the budget or max_samples, or
        the sample is not the next one (index first_index + count k, same k) or its board time
        is more than 32767 units off one step: finish() first."""
        lay = self.layout
        if not 1 <= decimation <= 255:
            raise codec.CodecError(f"decimation {decimation} outside 1..255")
        payload, sat = codec.encode_payload(lay.sample.name, **sample)
        raw = codec.decode_raw(lay.sample.id, payload)
        tf = lay.fields[lay.time_index]
        wide, _ = codec.quantise(lay.spec.fields[1], sample[tf.name])
        u = [int(raw[f.name]) % f.span for f in lay.fields]
        u[lay.time_index] = int(wide)
        n = self.count
        if n == 0:
            self.u = [u]
            self.first_index = index % TIME_SPAN
            self.decimation = decimation
            self.first_payload = payload
            self.saturated = sat
            return True
        if n >= lay.max_samples or decimation != self.decimation or \
                index % TIME_SPAN != (self.first_index + n * decimation) % TIME_SPAN:
            return False
        zmax = [list(z) for z in self.zmax]
        prev = self.u[-1]
        prev2 = self.u[-2] if n >= 2 else prev
        for i, f in enumerate(lay.fields):
            if i == lay.time_index:
                r = (u[i] - prev[i] - decimation * lay.time_step) % TIME_SPAN
                r = r - TIME_SPAN if r >= TIME_SPAN // 2 else r
                if not -32768 <= r <= 32767:
                    return False
                zmax[i][0] = max(zmax[i][0], zigzag(r))
                zmax[i][1] = zmax[i][0]
                continue
            r0 = _signed(u[i] - prev[i], f.span)
            r1 = _signed(u[i] - (2 * prev[i] - prev2[i]), f.span)
            zmax[i][0] = max(zmax[i][0], zigzag(r0))
            zmax[i][1] = max(zmax[i][1], zigzag(r1))
        if self._payload_size(n + 1, zmax) + g.FRAME_OVERHEAD > self.budget:
            return False
        self.u.append(u)
        self.zmax = zmax
        self.saturated = sat
        return True

    def payload(self) -> bytes:
        lay = self.layout
        n = self.count
        if n == 0:
            raise codec.CodecError("empty batch")
        pred, width = self._widths(self.zmax)
        head = {"first_index": self.first_index, "t_first": 0, "count": n,
                "decimation": self.decimation}
        hdr = bytearray(_payload.STRUCTS[lay.spec.name].build(head))
        t_off = lay.spec.fields[1].offset
        hdr[t_off:t_off + 4] = int(self.u[0][lay.time_index]).to_bytes(4, "little")
        desc = BitWriter()
        for i in range(len(lay.fields)):
            if i != lay.time_index:
                desc.put(pred[i], 1)
            desc.put(width_code(width[i]), WIDTH_CODE_BITS)
        desc_b = desc.bytes().ljust(lay.descriptor_size, b"\0")
        tf = lay.fields[lay.time_index]
        first = self.first_payload[:tf.offset] + self.first_payload[tf.offset + tf.size:]
        res = BitWriter()
        for s in range(1, n):
            cur, prev = self.u[s], self.u[s - 1]
            prev2 = self.u[s - 2] if s >= 2 else prev
            for i, f in enumerate(lay.fields):
                if i == lay.time_index:
                    r = _signed(cur[i] - prev[i] - self.decimation * lay.time_step, TIME_SPAN)
                elif pred[i]:
                    r = _signed(cur[i] - (2 * prev[i] - prev2[i]), f.span)
                else:
                    r = _signed(cur[i] - prev[i], f.span)
                res.put(zigzag(r), width[i])
        return bytes(hdr) + desc_b + first + res.bytes()

    def finish(self, seq: int) -> bytes:
        """The batch as one frame with sequence number `seq`; the encoder is then empty."""
        frame = codec.frame_bytes(self.layout.spec.id, seq, self.payload())
        self.clear()
        return frame


@dataclass
class DecodedBatch:
    first_index: int
    t_first: int  # wide board time of the first sample, raw units
    count: int
    decimation: int
    index: np.ndarray  # int64, sample index of each sample (first_index + i k, not reduced)
    time: np.ndarray  # int64, wide board time of each sample (raw units, not reduced)
    raw: dict  # sample field name -> int64 array of wire values (signed types signed)


def expected_payload_size(payload: bytes, name: str = "TelemetryBatch") -> int:
    """The payload length the header and descriptor of `payload` imply; 0 if they are invalid
    (count or decimation 0, or the bytes too short to tell)."""
    lay = layout(name)
    need = lay.header_size + lay.descriptor_size
    if len(payload) < need:
        return 0
    hdr = _payload.unpack_payload(lay.spec, bytes(payload[:lay.header_size]))
    if hdr["count"] < 1 or hdr["decimation"] < 1:
        return 0
    widths = _descriptor(lay, payload)[1]
    bits = (hdr["count"] - 1) * sum(widths)
    return need + lay.first_size + (bits + 7) // 8


def _descriptor(lay: Layout, payload: bytes) -> tuple[list[int], list[int]]:
    acc = int.from_bytes(payload[lay.header_size:lay.header_size + lay.descriptor_size], "little")
    pred, width = [], []
    for i in range(len(lay.fields)):
        p = 0
        if i != lay.time_index:
            p = acc & 1
            acc >>= 1
        pred.append(p)
        width.append(code_width(acc & 0xF))
        acc >>= WIDTH_CODE_BITS
    return pred, width


def decode_batch(payload: bytes, name: str = "TelemetryBatch") -> DecodedBatch:
    """Decodes one batch payload; CodecError if its length is not the one it implies."""
    import numpy as np

    lay = layout(name)
    if expected_payload_size(payload, name) != len(payload):
        raise codec.CodecError(f"{lay.spec.name}: inconsistent payload of {len(payload)} bytes")
    hdr = _payload.unpack_payload(lay.spec, bytes(payload[:lay.header_size]))
    n, k = hdr["count"], hdr["decimation"]
    pred, width = _descriptor(lay, payload)
    pos = lay.header_size + lay.descriptor_size
    first = payload[pos:pos + lay.first_size]
    tf = lay.fields[lay.time_index]
    full = first[:tf.offset] + bytes(tf.size) + first[tf.offset:]
    r0 = codec.decode_raw(lay.sample.id, full)
    u = [[int(r0[f.name]) % f.span for f in lay.fields]]
    u[0][lay.time_index] = hdr["t_first"]
    acc = int.from_bytes(payload[pos + lay.first_size:], "little")
    for s in range(1, n):
        prev = u[-1]
        prev2 = u[-2] if s >= 2 else prev
        cur = []
        for i, f in enumerate(lay.fields):
            z = acc & ((1 << width[i]) - 1)
            acc >>= width[i]
            r = unzigzag(z)
            if i == lay.time_index:
                cur.append(prev[i] + k * lay.time_step + r)
            elif pred[i]:
                cur.append((2 * prev[i] - prev2[i] + r) % f.span)
            else:
                cur.append((prev[i] + r) % f.span)
        u.append(cur)
    arr = np.array(u, dtype=np.int64).reshape(n, len(lay.fields))
    raw = {}
    for i, f in enumerate(lay.fields):
        col = arr[:, i] if i != lay.time_index else arr[:, i] % f.span
        if f.raw_min < 0:
            col = np.where(col > f.raw_max, col - f.span, col)
        raw[f.name] = col
    return DecodedBatch(first_index=hdr["first_index"], t_first=hdr["t_first"], count=n,
                        decimation=k, index=hdr["first_index"] + k * np.arange(n, dtype=np.int64),
                        time=arr[:, lay.time_index].copy(), raw=raw)


# -- many batch frames at once (the bulk decoder) -------------------------------------------

def _gather(a: np.ndarray, pos: np.ndarray, size: int) -> np.ndarray:
    """Little-endian unsigned values of `size` bytes at positions `pos` of the uint8 array a."""
    import numpy as np

    v = a[pos].astype(np.int64)
    for j in range(1, size):
        v |= a[pos + j].astype(np.int64) << (8 * j)
    return v


def _headers(lay: Layout, a: np.ndarray, p0: np.ndarray):
    """(header fields, predictor per field, width per field) of the batch payloads starting at
    p0 in `a` (each at least header + descriptor bytes long): (N,) arrays, (N, F) arrays."""
    import numpy as np

    hdr = {f.name: _gather(a, p0 + f.offset, f.size) for f in lay.spec.fields}
    nf = len(lay.fields)
    d0 = p0 + lay.header_size
    bits = np.unpackbits(a[d0[:, None] + np.arange(lay.descriptor_size)], axis=1, bitorder="little")
    pred = np.zeros((p0.size, nf), dtype=np.int64)
    width = np.zeros((p0.size, nf), dtype=np.int64)
    pos = 0
    for i in range(nf):  # the descriptor's bit layout (see _descriptor)
        if i != lay.time_index:
            pred[:, i] = bits[:, pos]
            pos += 1
        code = (bits[:, pos:pos + WIDTH_CODE_BITS].astype(np.int64) << np.arange(WIDTH_CODE_BITS)).sum(axis=1)
        width[:, i] = np.where(code <= 14, code, 16)
        pos += WIDTH_CODE_BITS
    return hdr, pred, width


def expected_payload_sizes(a: np.ndarray, p0: np.ndarray, length: np.ndarray,
                           name: str | int = "TelemetryBatch") -> np.ndarray:
    """expected_payload_size of many payloads at once: payload k is a[p0[k]:p0[k] + length[k]]
    (`a` holds at least header + descriptor bytes from each p0 on)."""
    import numpy as np

    lay = layout(name)
    need = lay.header_size + lay.descriptor_size
    out = np.zeros(p0.size, dtype=np.int64)
    ok = length >= need
    if not ok.any():
        return out
    hdr, _, width = _headers(lay, a, p0[ok])
    count, dec = hdr["count"], hdr["decimation"]
    size = need + lay.first_size + ((count - 1) * width.sum(axis=1) + 7) // 8
    out[ok] = np.where((count >= 1) & (dec >= 1), size, 0)
    return out


@dataclass
class DecodedBatches:
    """The samples of many batch frames, in order (the arrays of every frame's DecodedBatch
    concatenated)."""

    count: np.ndarray  # int64 per frame
    first_index: np.ndarray  # int64 per frame
    decimation: np.ndarray  # int64 per frame
    index: np.ndarray  # int64 per sample (not reduced)
    time: np.ndarray  # int64 per sample: wide board time, raw units (not reduced)
    raw: dict  # sample field name -> int64 array per sample of wire values (signed types signed)


def decode_batches(a: np.ndarray, p0: np.ndarray, name: str | int = "TelemetryBatch") -> DecodedBatches:
    """decode_batch of many consistent batch payloads at once, vectorised over every sample of
    every frame: payload k starts at a[p0[k]] (uint8 array; its length must be the one its
    header implies, as the frame search checks). Equal to concatenating decode_batch's arrays."""
    import numpy as np

    lay = layout(name)
    nf, ti = len(lay.fields), lay.time_index
    a = np.concatenate((a, np.zeros(3, dtype=np.uint8)))  # the 3-byte reads below may run past the end
    p0 = np.asarray(p0, dtype=np.int64)
    hdr, pred, width = _headers(lay, a, p0)
    count, k = hdr["count"], hdr["decimation"]
    t_field = lay.spec.fields[1].name  # t_first
    # the first sample: its payload without the time field, exact wire values (unsigned)
    f0 = p0 + lay.header_size + lay.descriptor_size
    tf = lay.fields[ti]
    first = np.empty((p0.size, nf), dtype=np.int64)
    for i, f in enumerate(lay.fields):
        if i == ti:
            first[:, i] = hdr[t_field]
        else:
            first[:, i] = _gather(a, f0 + f.offset - (tf.size if f.offset > tf.offset else 0), f.size)
    # residuals: sample s >= 1 of frame j, field i at bit (s - 1) W_j + (prefix width)_ji
    nres = count - 1
    rows = int(nres.sum())
    frame = np.repeat(np.arange(p0.size), nres)
    start = np.zeros(p0.size, dtype=np.int64)  # first residual row of each frame
    if p0.size:
        start[1:] = np.cumsum(nres)[:-1]
    s = np.arange(rows, dtype=np.int64) - start[frame]  # 0-based residual number in its frame
    total_w = width.sum(axis=1)
    prefix = np.cumsum(width, axis=1) - width
    bit = ((f0 + lay.first_size) * 8)[frame][:, None] + (s * total_w[frame])[:, None] + prefix[frame]
    byte = bit >> 3
    word = a[byte].astype(np.int64) | (a[byte + 1].astype(np.int64) << 8) | (a[byte + 2].astype(np.int64) << 16)
    z = (word >> (bit & 7)) & ((np.int64(1) << width[frame]) - 1)
    r = (z >> 1) ^ -(z & 1)  # unzigzag
    r[:, ti] += (k * lay.time_step)[frame]
    # u[s] = u[s-1] + r[s] (previous-sample predictor, and the time field);
    # u[s] = 2 u[s-1] - u[s-2] + r[s], u[1] = u[0] + r[1] (linear): differences d = cumsum(r)
    c1 = _segment_cumsum(r, start, frame)
    c2 = _segment_cumsum(c1, start, frame)
    u_res = first[frame] + np.where(pred[frame] == 1, c2, c1)
    # every sample in order: frame j's first sample, then its residual rows
    n = int(count.sum())
    out_start = np.zeros(p0.size, dtype=np.int64)
    if p0.size:
        out_start[1:] = np.cumsum(count)[:-1]
    u = np.empty((n, nf), dtype=np.int64)
    u[out_start] = first
    u[np.arange(rows) + frame + 1] = u_res  # residual row r of frame j goes after j + 1 firsts
    raw = {}
    for i, f in enumerate(lay.fields):
        col = u[:, i] % f.span
        if f.raw_min < 0:
            col = np.where(col > f.raw_max, col - f.span, col)
        raw[f.name] = col
    sample_frame = np.repeat(np.arange(p0.size), count)
    within = np.arange(n, dtype=np.int64) - out_start[sample_frame]
    return DecodedBatches(count=count, first_index=hdr["first_index"], decimation=k,
                          index=hdr["first_index"][sample_frame] + k[sample_frame] * within,
                          time=u[:, ti].copy(), raw=raw)


def _segment_cumsum(x: np.ndarray, start: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Cumulative sums of the rows of x (R, F) restarted at each frame's first row."""
    import numpy as np

    if x.shape[0] == 0:
        return x.copy()
    c = np.cumsum(x, axis=0)
    before = np.zeros((start.size, x.shape[1]), dtype=np.int64)
    nz = start > 0
    before[nz] = c[start[nz] - 1]
    return c - before[frame]
