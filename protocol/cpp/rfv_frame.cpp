// RFV framing runtime: CRC-16/CCITT-FALSE, frame writer, resynchronising parser, XBee 0x10.
#include "rfv_frame.hpp"

#include <cstring>

namespace rfv {
namespace proto {

namespace {

// CRC-16 tables of the CCITT polynomial 0x1021 (any init: CCITT-FALSE, XMODEM), built at compile
// time: v[0][x] is the register after the byte x << 8 (the usual one-byte table), v[k][x] the
// same carried through k more zero bytes, so that four bytes cost four table reads (slicing by
// four).
struct CrcTable {
    uint16_t v[4][256];
    constexpr CrcTable() : v() {
        for (unsigned i = 0; i < 256; ++i) {
            uint16_t c = static_cast<uint16_t>(i << 8);
            for (int k = 0; k < 8; ++k) {
                c = static_cast<uint16_t>((c & 0x8000u) ? ((c << 1) ^ 0x1021u) : (c << 1));
            }
            v[0][i] = c;
        }
        for (unsigned k = 1; k < 4; ++k) {
            for (unsigned i = 0; i < 256; ++i) {
                v[k][i] = static_cast<uint16_t>((v[k - 1][i] << 8) ^ v[0][v[k - 1][i] >> 8]);
            }
        }
    }
};
constexpr CrcTable kCrcTable{};

}  // namespace

uint16_t crc16(const uint8_t* data, std::size_t len, uint16_t crc) {
    // Four bytes b0..b3 at a time: with x = (crc << 16) ^ (b0 << 24 | b1 << 16 | b2 << 8 | b3),
    // the register after them is v[3][x >> 24] ^ v[2][x >> 16 & 0xFF] ^ v[1][x >> 8 & 0xFF] ^
    // v[0][x & 0xFF] (the CRC is linear in the register and the bytes): the same as four byte
    // steps, the rest byte by byte.
    const uint8_t* p = data;
    const uint8_t* const end4 = data + (len & ~std::size_t(3));
    for (; p != end4; p += 4) {
        const uint32_t x = (uint32_t(crc) << 16) ^ ((uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) |
                                                     (uint32_t(p[2]) << 8) | p[3]);
        crc = static_cast<uint16_t>(kCrcTable.v[3][x >> 24] ^ kCrcTable.v[2][(x >> 16) & 0xFFu] ^
                                    kCrcTable.v[1][(x >> 8) & 0xFFu] ^ kCrcTable.v[0][x & 0xFFu]);
    }
    for (; p != data + len; ++p) {
        crc = static_cast<uint16_t>((crc << 8) ^ kCrcTable.v[0][((crc >> 8) ^ *p) & 0xFFu]);
    }
    return crc;
}

std::size_t seal_frame(uint8_t msg_id, uint8_t seq, std::size_t len, uint8_t* out) {
    out[0] = kSync;
    out[1] = static_cast<uint8_t>(len);
    out[2] = msg_id;
    out[3] = seq;
    const uint16_t c = crc16(out + 1, len + 3);
    out[kHeaderSize + len] = static_cast<uint8_t>(c);
    out[kHeaderSize + len + 1] = static_cast<uint8_t>(c >> 8);
    return len + kFrameOverhead;
}

std::size_t write_frame(uint8_t msg_id, uint8_t seq, const uint8_t* payload, std::size_t len, uint8_t* out,
                        std::size_t cap) {
    if (len > kMaxPayload || cap < len + kFrameOverhead) return 0;
    if (len > 0) std::memmove(out + kHeaderSize, payload, len);
    return seal_frame(msg_id, seq, len, out);
}

// ------------------------------------------------------------------------------ FrameParser

void FrameParser::reset() { *this = FrameParser(accept_); }

bool FrameParser::accepts(uint8_t msg_id) const {
    Direction d = Direction::board_to_host;
    if (!direction_of(msg_id, &d)) return false;
    switch (accept_) {
        case Accept::board_to_host:
            return d == Direction::board_to_host;
        case Accept::host_to_board:
            return d == Direction::host_to_board;
        case Accept::any:
            break;
    }
    return true;
}

void FrameParser::drop(std::size_t count) {
    std::memmove(buf_, buf_ + count, n_ - count);
    n_ -= count;
}

bool FrameParser::scan() {
    while (n_ > 0) {
        if (buf_[0] != kSync) {
            drop(1);
            ++bytes_discarded_;
            continue;
        }
        if (n_ < kHeaderSize) return false;
        const std::size_t size = buf_[1];
        if (!payload_len_ok(buf_[2], size) || !accepts(buf_[2])) {
            drop(1);
            ++bytes_discarded_;
            continue;
        }
        const std::size_t total = size + kFrameOverhead;
        if (n_ < total) return false;
        if (!payload_consistent(buf_[2], buf_ + kHeaderSize, size)) {
            drop(1);
            ++bytes_discarded_;
            continue;
        }
        const uint16_t want = static_cast<uint16_t>(buf_[total - 2] | (buf_[total - 1] << 8));
        if (crc16(buf_ + 1, total - 3) != want) {
            ++crc_failures_;
            drop(1);
            ++bytes_discarded_;
            continue;
        }
        frame_.msg_id = buf_[2];
        frame_.seq = buf_[3];
        frame_.payload = buf_ + kHeaderSize;
        frame_.len = size;
        // A board restart (docs/protocol.md, Sequence numbers and restarts): a Telemetry frame
        // flagged streaming_restarted that is not the first Telemetry frame starts a new boot
        // segment; the sequence step into it is not a loss.
        bool restart = false;
        if (frame_.msg_id == Telemetry::kId) {
            Telemetry t;
            if (decode(frame_.payload, frame_.len, &t) &&
                (t.flags & TelemetryFlags::streaming_restarted) != 0) {
                restart = have_telemetry_;
            }
            have_telemetry_ = true;
        } else if (frame_.msg_id == TelemetryBatch::kId) {
            // also a batch whose first sample index (the header's first field) is behind the
            // previous batch's: the flagged batch itself may have been lost
            const uint32_t index = detail::get_u32(frame_.payload);
            const bool back = have_index_ && index - last_index_ >= 0x80000000u;  // u32 arithmetic
            if ((frame_.payload[TelemetryBatchLayout::kFirstFlagsOffset] &
                 TelemetryFlags::streaming_restarted) != 0 || back)
                restart = have_telemetry_;
            have_telemetry_ = true;
            have_index_ = true;
            last_index_ = index;
        }
        if (restart) {
            ++restarts_;
        } else if (have_seq_) {
            seq_gaps_ += static_cast<uint8_t>(frame_.seq - last_seq_ - 1u);
        }
        have_seq_ = true;
        last_seq_ = frame_.seq;
        ++frames_;
        ready_ = true;
        return true;
    }
    return false;
}

bool FrameParser::next() {
    if (ready_) {
        drop(frame_.len + kFrameOverhead);
        ready_ = false;
    }
    return scan();
}

bool FrameParser::push(uint8_t byte) {
    if (ready_) {
        drop(frame_.len + kFrameOverhead);
        ready_ = false;
    }
    // scan() leaves fewer than kMaxFrameSize bytes buffered, so there is always room.
    buf_[n_++] = byte;
    return scan();
}

bool FrameParser::push_some(const uint8_t* data, std::size_t len, std::size_t* used) {
    if (len == 0) {
        *used = 0;
        return false;
    }
    if (ready_) {
        drop(frame_.len + kFrameOverhead);
        ready_ = false;
    }
    // scan() decides nothing on a frame start until its header is complete, and then nothing
    // until the whole frame is there: the bytes up to there are only stored. A buffered frame
    // start with a whole header has passed the header checks (scan() drops it otherwise).
    std::size_t n = 1;
    if (n_ == 0 ? data[0] == kSync : buf_[0] == kSync) {
        n = n_ < kHeaderSize ? kHeaderSize - n_ : buf_[1] + kFrameOverhead - n_;
    }
    if (n > len) n = len;
    std::memcpy(buf_ + n_, data, n);
    n_ += n;
    *used = n;
    return scan();
}

// ------------------------------------------------------------------------------------- XBee

namespace {

// Appends one byte of frame data (escaping it in API mode 2); returns false if out is full.
bool put(uint8_t b, bool escaped, uint8_t* out, std::size_t cap, std::size_t* n) {
    const bool esc = escaped && (b == kXbeeStart || b == kXbeeEscape || b == 0x11 || b == 0x13);
    if (*n + (esc ? 2u : 1u) > cap) return false;
    if (esc) {
        out[(*n)++] = kXbeeEscape;
        out[(*n)++] = static_cast<uint8_t>(b ^ 0x20u);
    } else {
        out[(*n)++] = b;
    }
    return true;
}

// Sum of data[0..len) modulo 2^32 (the API checksum needs its low byte): four bytes per load,
// added as two 16-bit lanes (a lane overflows only after 128 words, twice kXbeeMaxRfPayload).
unsigned byte_sum(const uint8_t* data, std::size_t len) {
    uint32_t lanes = 0;
    std::size_t i = 0;
    for (; i + 4 <= len; i += 4) {
        uint32_t w;
        std::memcpy(&w, data + i, 4);
        lanes += (w & 0x00FF00FFu) + ((w >> 8) & 0x00FF00FFu);
    }
    unsigned sum = (lanes & 0xFFFFu) + (lanes >> 16);
    for (; i < len; ++i) sum += data[i];
    return sum;
}
static_assert(kXbeeMaxRfPayload <= 512, "byte_sum's 16-bit lanes hold the sum of at most 512 bytes");

}  // namespace

std::size_t xbee_transmit_request(const XbeeTxOptions& opt, const uint8_t* rf, std::size_t rf_len,
                                  uint8_t* out, std::size_t cap) {
    if (rf_len == 0 || rf_len > kXbeeMaxRfPayload || cap < 1) return 0;
    const std::size_t length = kXbeeTxOverhead - 4 + rf_len;  // frame data bytes (type .. rf)
    uint8_t head[16];
    std::size_t h = 0;
    head[h++] = static_cast<uint8_t>(length >> 8);
    head[h++] = static_cast<uint8_t>(length);
    head[h++] = kXbeeTransmitRequest;
    head[h++] = opt.frame_id;
    for (int i = 7; i >= 0; --i) head[h++] = static_cast<uint8_t>(opt.dest64 >> (8 * i));
    head[h++] = static_cast<uint8_t>(opt.dest16 >> 8);
    head[h++] = static_cast<uint8_t>(opt.dest16);
    head[h++] = opt.radius;
    head[h++] = opt.options;
    std::size_t n = 0;
    unsigned sum = 0;
    for (std::size_t i = 2; i < h; ++i) sum += head[i];
    if (!opt.escaped) {  // API mode 1: header and RF data as they are (the hot path: one batch per request)
        if (1 + h + rf_len + 1 > cap) return 0;
        out[n++] = kXbeeStart;
        std::memcpy(out + n, head, h);
        n += h;
        std::memcpy(out + n, rf, rf_len);
        n += rf_len;
        sum += byte_sum(rf, rf_len);
    } else {
        out[n++] = kXbeeStart;
        for (std::size_t i = 0; i < h; ++i) {
            if (!put(head[i], opt.escaped, out, cap, &n)) return 0;
        }
        for (std::size_t i = 0; i < rf_len; ++i) {
            sum += rf[i];
            if (!put(rf[i], opt.escaped, out, cap, &n)) return 0;
        }
    }
    if (!put(static_cast<uint8_t>(0xFFu - (sum & 0xFFu)), opt.escaped, out, cap, &n)) return 0;
    return n;
}

bool XbeePacker::add(const uint8_t* frame, std::size_t len) {
    const std::size_t limit =
        opt_.max_rf_payload < kXbeeMaxRfPayload ? opt_.max_rf_payload : kXbeeMaxRfPayload;
    if (len == 0 || n_ + len > limit) return false;
    std::memcpy(rf_ + n_, frame, len);
    n_ += len;
    ++frames_;
    return true;
}

std::size_t XbeePacker::flush(uint8_t* out, std::size_t cap) {
    if (n_ == 0) return 0;
    const std::size_t written = xbee_transmit_request(opt_, rf_, n_, out, cap);
    if (written == 0) return 0;
    n_ = 0;
    frames_ = 0;
    if (opt_.frame_id != 0)
        opt_.frame_id = static_cast<uint8_t>(opt_.frame_id == 255 ? 1 : opt_.frame_id + 1);
    return written;
}

}  // namespace proto
}  // namespace rfv
