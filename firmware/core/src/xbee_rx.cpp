#include "rfv/xbee_rx.hpp"

#include <cstring>

namespace rfv {

void XbeeRx::drop(size_t k) {
    if (k >= n_) {
        n_ = 0;
        return;
    }
    std::memmove(buf_, buf_ + k, n_ - k);
    n_ -= k;
}

bool XbeeRx::push_escaped(uint8_t b) {
    if (b == 0x7E) {  // a raw 0x7E starts a frame, whatever came before
        if (in_frame_ && n_ > 1) ++bad_;  // the previous frame was cut short
        buf_[0] = 0x7E;
        n_ = 1;
        in_frame_ = true;
        esc_ = false;
        return false;
    }
    if (!in_frame_) return false;
    if (b == 0x7D) {
        esc_ = true;
        return false;
    }
    if (esc_) {
        b = uint8_t(b ^ 0x20);
        esc_ = false;
    }
    buf_[n_++] = b;
    if (n_ < 3) return false;
    const size_t flen = (size_t(buf_[1]) << 8) | buf_[2];
    if (flen == 0 || flen + 4 > sizeof buf_) {
        ++bad_;
        in_frame_ = false;
        n_ = 0;
        return false;
    }
    if (n_ < flen + 4) return false;
    in_frame_ = false;
    n_ = 0;
    uint8_t sum = 0;
    for (size_t i = 0; i < flen + 1; ++i) sum = uint8_t(sum + buf_[3 + i]);
    if (sum != 0xFF) {
        ++bad_;
        return false;
    }
    if (buf_[3] != 0x90 || flen < 12) {
        other_frame(buf_ + 3, flen);
        return false;
    }
    rf_len_ = flen - 12;
    std::memcpy(rf_, buf_ + 15, rf_len_);
    return true;
}

bool XbeeRx::push(uint8_t b) {
    if (escaped_) return push_escaped(b);
    if (n_ == sizeof buf_) drop(1);
    buf_[n_++] = b;
    return scan();
}

bool XbeeRx::push_some(const uint8_t* data, size_t len, size_t* used) {
    if (len == 0) {
        *used = 0;
        return false;
    }
    if (escaped_ || n_ == sizeof buf_) {
        *used = 1;
        return push(data[0]);
    }
    // scan() decides nothing on a frame start until its length field is complete (3 bytes)
    // and then nothing until the whole frame is there: the bytes up to there are only stored.
    // A buffered frame start with 3 bytes or more has passed the length check (scan() drops
    // it otherwise).
    size_t n = 1;
    if (n_ == 0 ? data[0] == 0x7E : buf_[0] == 0x7E) {
        n = n_ < 3 ? 3 - n_ : ((size_t(buf_[1]) << 8) | buf_[2]) + 4 - n_;
    }
    if (n > len) n = len;
    std::memcpy(buf_ + n_, data, n);
    n_ += n;
    *used = n;
    return scan();
}

bool XbeeRx::scan() {
    for (;;) {
        while (n_ > 0 && buf_[0] != 0x7E) drop(1);
        if (n_ < 3) return false;
        const size_t flen = (size_t(buf_[1]) << 8) | buf_[2];
        if (flen == 0 || flen + 4 > sizeof buf_) {
            ++bad_;
            drop(1);
            continue;
        }
        if (n_ < flen + 4) return false;
        uint8_t sum = 0;
        for (size_t i = 0; i < flen + 1; ++i) sum = uint8_t(sum + buf_[3 + i]);
        if (sum != 0xFF) {
            ++bad_;
            drop(1);
            continue;
        }
        const bool rx = buf_[3] == 0x90 && flen >= 12;
        if (rx) {
            // frame data: type(1) src64(8) src16(2) options(1) rf...
            rf_len_ = flen - 12;
            std::memcpy(rf_, buf_ + 15, rf_len_);
            drop(flen + 4);
            return true;
        }
        other_frame(buf_ + 3, flen);
        drop(flen + 4);
    }
}

void XbeeRx::other_frame(const uint8_t* data, size_t len) {
    if (data[0] == 0x8B && len >= 7) {  // type, frame id, dest16 (2), retries, delivery, discovery
        if (data[5] == 0x00)
            ++tx_ok_;
        else
            ++tx_failed_;
    }
}

}  // namespace rfv
