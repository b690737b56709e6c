#include "rfv/vn100_parser.hpp"

#include <cstring>

namespace rfv {

uint8_t vn100_xor8(const uint8_t* data, size_t len) {
    uint8_t x = 0;
    for (size_t i = 0; i < len; ++i) x ^= data[i];
    return x;
}

namespace {
uint64_t le_u64(const uint8_t* p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
float le_f32(const uint8_t* p) {
    const uint32_t u = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
}
int hex_value(uint8_t c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}
}  // namespace

void Vn100Parser::reset() {
    len_ = 0;
    line_len_ = 0;
    line_[0] = '\0';
    packets_ = crc_errors_ = bad_lines_ = discarded_ = 0;
}

void Vn100Parser::push(uint8_t b) {
    if (len_ == sizeof buf_) drop(1);  // cannot happen when next() is drained after each push
    buf_[len_++] = b;
}

size_t Vn100Parser::push_some(const uint8_t* data, size_t len) {
    if (len == 0) return 0;
    if (len_ == sizeof buf_) drop(1);  // as push()
    // next() decides nothing on a binary packet until its 4th byte (group and fields) and its
    // 38th (CRC): up to there the bytes are only stored. A buffered packet start has passed the
    // header check if it has 4 bytes or more (next() drops it otherwise).
    // On an ASCII line it decides at a '\n', at a byte that cannot be in a line and when the
    // line outgrows kMaxLine: the bytes are taken up to the first of these.
    const uint8_t first = len_ == 0 ? data[0] : buf_[0];
    if (len_ == 0 && first != kSync && first != '$') {
        // garbage (a sensor at another baud, say): next() would discard it byte by byte up to
        // the next possible start of a packet or a line; counted the same way, not stored
        size_t k = 1;
        while (k < len && data[k] != kSync && data[k] != '$') ++k;
        discarded_ += uint32_t(k);
        return k;
    }
    size_t n = 1;
    if (first == kSync) {
        n = (len_ < 4 ? 4 : kPacketLen) - len_;
        if (n > len) n = len;
    } else if (first == '$') {
        const size_t cap = len_ <= kMaxLine ? kMaxLine + 1 - len_ : 1;  // len_ <= kMaxLine between calls
        n = 0;
        while (n < len && n < cap) {
            const uint8_t c = data[n++];
            if (c == '\n' || (c != '\r' && (c < 0x20 || c > 0x7E))) break;
        }
    }
    std::memcpy(buf_ + len_, data, n);
    len_ += n;
    return n;
}

void Vn100Parser::drop(size_t n) {
    if (n >= len_) {
        len_ = 0;
        return;
    }
    std::memmove(buf_, buf_ + n, len_ - n);
    len_ -= n;
}

Vn100Parser::Event Vn100Parser::try_binary() {
    if (len_ >= 4 && (buf_[1] != kGroup || (uint16_t(buf_[2]) | uint16_t(buf_[3]) << 8) != kFields)) {
        ++discarded_;  // not a packet of our output configuration: resync at the next byte
        drop(1);
        return Event::None;
    }
    if (len_ < kPacketLen) return Event::None;
    if (vn100_crc16(buf_ + 1, kPacketLen - 1) != 0) {
        ++crc_errors_;
        drop(1);
        return Event::None;
    }
    const uint8_t* p = buf_ + 4;
    sample_.time_startup_ns = le_u64(p);
    for (int i = 0; i < 3; ++i) sample_.ypr_deg[i] = le_f32(p + 8 + 4 * i);
    for (int i = 0; i < 3; ++i) sample_.rate[i] = le_f32(p + 20 + 4 * i);
    ++packets_;
    drop(kPacketLen);
    return Event::Sample;
}

Vn100Parser::Event Vn100Parser::try_line() {
    // buf_[0] == '$'
    for (size_t i = 1; i < len_; ++i) {
        const uint8_t c = buf_[i];
        if (c == '\n') {
            // Expect "$body*XX\r\n" (8-bit XOR) or "$body*XXXX\r\n" (CRC-16, register 30).
            size_t body = 0;
            bool ok = false;
            if (i >= 5 && buf_[i - 1] == '\r' && buf_[i - 4] == '*') {
                const int hi = hex_value(buf_[i - 3]), lo = hex_value(buf_[i - 2]);
                body = i - 5;  // bytes between '$' and '*'
                ok = hi >= 0 && lo >= 0 && vn100_xor8(buf_ + 1, body) == uint8_t(hi << 4 | lo);
            } else if (i >= 7 && buf_[i - 1] == '\r' && buf_[i - 6] == '*') {
                int v = 0;
                ok = true;
                for (size_t k = i - 5; k < i - 1; ++k) {
                    const int d = hex_value(buf_[k]);
                    ok = ok && d >= 0;
                    v = v * 16 + (d < 0 ? 0 : d);
                }
                body = i - 7;
                ok = ok && vn100_crc16(buf_ + 1, body) == uint16_t(v);
            }
            if (ok) {
                std::memcpy(line_, buf_ + 1, body);
                line_[body] = '\0';
                line_len_ = body;
                drop(i + 1);
                return Event::Line;
            }
            ++bad_lines_;
            drop(i + 1);
            return Event::None;
        }
        if (c != '\r' && (c < 0x20 || c > 0x7E)) {
            // A binary byte inside a line: the line was cut; restart at that byte.
            ++bad_lines_;
            drop(i);
            return Event::None;
        }
    }
    if (len_ > kMaxLine) {
        ++bad_lines_;
        drop(1);
    }
    return Event::None;
}

Vn100Parser::Event Vn100Parser::next() {
    for (;;) {
        if (len_ == 0) return Event::None;
        const size_t before = len_;
        Event ev;
        if (buf_[0] == kSync) {
            ev = try_binary();
        } else if (buf_[0] == '$') {
            ev = try_line();
        } else {
            // Skip to the next possible start of a packet or a line in one move.
            size_t k = 1;
            while (k < len_ && buf_[k] != kSync && buf_[k] != '$') ++k;
            discarded_ += uint32_t(k);
            drop(k);
            continue;
        }
        if (ev != Event::None) return ev;
        if (len_ == before) return Event::None;  // need more bytes
    }
}

}  // namespace rfv
