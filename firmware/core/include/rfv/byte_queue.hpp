// Fixed-capacity byte FIFO (no heap). Single producer / single consumer within one thread of the
// core; the board copies bytes in and out through the C ABI.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace rfv {

template <size_t N>
class ByteQueue {
public:
    size_t size() const { return count_; }
    size_t free_space() const { return N - count_; }
    void clear() { head_ = tail_ = count_ = 0; }

    // Pushes as many bytes as fit; returns how many. At most two block copies (before and
    // after the wrap): a whole frame costs a memcpy, not a loop per byte.
    size_t push(const uint8_t* data, size_t len) {
        const size_t n = len < N - count_ ? len : N - count_;
        const size_t first = n < N - head_ ? n : N - head_;
        std::memcpy(buf_ + head_, data, first);
        std::memcpy(buf_, data + first, n - first);
        head_ = (head_ + n) % N;
        count_ += n;
        return n;
    }

    // Pushes all `len` bytes or none (for whole frames).
    bool push_all(const uint8_t* data, size_t len) {
        if (len > free_space()) return false;
        push(data, len);
        return true;
    }

    size_t pop(uint8_t* out, size_t max) {
        const size_t n = max < count_ ? max : count_;
        const size_t first = n < N - tail_ ? n : N - tail_;
        std::memcpy(out, buf_ + tail_, first);
        std::memcpy(out + first, buf_, n - first);
        tail_ = (tail_ + n) % N;
        count_ -= n;
        return n;
    }

    // The bytes at the front up to the end of the buffer (the rest, after the wrap, comes with
    // the next call): *data points at them, the return value is how many. Consumed by
    // consume(n) with n at most that many, so a parser reads them in place, without a copy.
    size_t peek(const uint8_t** data) const {
        *data = buf_ + tail_;
        return count_ < N - tail_ ? count_ : N - tail_;
    }
    void consume(size_t n) {
        tail_ = (tail_ + n) % N;
        count_ -= n;
    }

    bool pop_one(uint8_t* b) {
        if (count_ == 0) return false;
        *b = buf_[tail_];
        tail_ = (tail_ + 1) % N;
        --count_;
        return true;
    }

private:
    uint8_t buf_[N] = {};
    size_t head_ = 0, tail_ = 0, count_ = 0;
};

}  // namespace rfv
