// RFV protocol runtime (hand-written, static): the field packing the generated rfv_protocol.hpp
// uses (as nanopb's generated code uses pb.h): little-endian byte access, the quantisation rule
// (identical to host/rfv/protocol/codec.py), and the bit packing and size rule of batch
// messages. C++17, no heap, no exceptions, no hardware headers.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace rfv {
namespace proto {

namespace detail {

// Little-endian stores and loads.
inline void put_u8(uint8_t* p, uint8_t v) { p[0] = v; }
inline void put_u16(uint8_t* p, uint16_t v) {
    p[0] = static_cast<uint8_t>(v);
    p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put_u32(uint8_t* p, uint32_t v) {
    p[0] = static_cast<uint8_t>(v);
    p[1] = static_cast<uint8_t>(v >> 8);
    p[2] = static_cast<uint8_t>(v >> 16);
    p[3] = static_cast<uint8_t>(v >> 24);
}
inline void put_f32(uint8_t* p, double v) {
    const float f = static_cast<float>(v);
    uint32_t u = 0;
    std::memcpy(&u, &f, sizeof u);
    put_u32(p, u);
}
inline uint8_t get_u8(const uint8_t* p) { return p[0]; }
inline uint16_t get_u16(const uint8_t* p) {
    return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
inline uint32_t get_u32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
           (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
inline double get_f32(const uint8_t* p) {
    const uint32_t u = get_u32(p);
    float f = 0.0f;
    std::memcpy(&f, &u, sizeof f);
    return static_cast<double>(f);
}
// Saturating quantisation: round to nearest (ties to even); beyond [lo, hi] -> the nearer
// end and *sat = true; NaN -> 0 and *sat = true.
inline int64_t quantise_saturate(double value, double scale, int64_t lo, int64_t hi, bool* sat) {
    const double r = value / scale;
    if (std::isnan(r)) {
        *sat = true;
        return 0;
    }
    const double q = std::nearbyint(r);
    if (q > static_cast<double>(hi)) {
        *sat = true;
        return hi;
    }
    if (q < static_cast<double>(lo)) {
        *sat = true;
        return lo;
    }
    // q is an integer in [lo, hi]: a 32-bit conversion (one VCVT on the Cortex-M7, whose FPU
    // has no 64-bit one) gives it exactly wherever the range allows; lo and hi are constants of
    // the generated call, so only one of these lines remains.
    if (lo >= INT32_MIN && hi <= INT32_MAX) return static_cast<int32_t>(q);
    if (lo >= 0 && hi <= static_cast<int64_t>(UINT32_MAX)) return static_cast<uint32_t>(q);
    return static_cast<int64_t>(q);
}
// Wrapping quantisation: value / scale reduced modulo span (exact fmod), rounded to nearest
// (ties to even), then brought into [lo, lo + span). Non-finite -> 0 and *sat = true.
inline int64_t quantise_wrap(double value, double scale, int64_t lo, int64_t span, bool* sat) {
    const double r = value / scale;
    if (!std::isfinite(r)) {
        *sat = true;
        return 0;
    }
    const double f = std::nearbyint(std::fmod(r, static_cast<double>(span)));  // |f| <= span
    // an integer: converted exactly in 32 bits where |f| <= span < 2^31 (see quantise_saturate)
    int64_t q = span < INT32_MAX ? static_cast<int32_t>(f) : static_cast<int64_t>(f);
    if (q < lo) q += span;
    if (q >= lo + span) q -= span;
    return q;
}

}  // namespace detail

namespace batch {

// Width codes of the batch descriptor: 0..14 bits as themselves, 15 for 16 bits.
constexpr unsigned kWidthCodeBits = 4;
constexpr unsigned kWideCode = 15;

constexpr unsigned code_width(unsigned code) { return code <= 14 ? code : 16; }
constexpr unsigned width_code(unsigned width) { return width <= 14 ? width : kWideCode; }

// Bits needed for z, as a coded width (15 rounds up to 16). One count-leading-zeros (CLZ on
// the Cortex-M7) instead of a shift loop: the encoder calls it for every field of every sample.
constexpr unsigned coded_width(uint32_t z) {
    const unsigned w = z == 0 ? 0u : 32u - static_cast<unsigned>(__builtin_clz(z));
    return w <= 14 ? w : 16;
}

// Zigzag coding of a residual r in [-32768, 32767]: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...
constexpr uint32_t zigzag(int32_t r) {
    return r >= 0 ? static_cast<uint32_t>(r) << 1 : (static_cast<uint32_t>(-(r + 1)) << 1) | 1u;
}
constexpr int32_t unzigzag(uint32_t z) {
    return (z & 1u) ? -static_cast<int32_t>(z >> 1) - 1 : static_cast<int32_t>(z >> 1);
}

// LSB-first bit writer: whole bytes are stored as they fill (a 32-bit accumulator holds the
// bits not yet stored), so a value costs a shift, an OR and at most three stores; flush()
// stores the last partial byte (its unused high bits zero). Values of at most 24 bits.
class BitWriter {
public:
    explicit BitWriter(uint8_t* out) : out_(out) {}
    void put(uint32_t value, unsigned width) {
        acc_ |= (value & ((1u << width) - 1u)) << n_;
        n_ += width;
        while (n_ >= 8) {
            *out_++ = static_cast<uint8_t>(acc_);
            acc_ >>= 8;
            n_ -= 8;
            ++bytes_;
        }
    }
    void flush() {
        if (n_ != 0) {
            *out_++ = static_cast<uint8_t>(acc_);
            ++bytes_;
            acc_ = 0;
            n_ = 0;
        }
    }
    std::size_t bytes() const { return bytes_ + (n_ != 0 ? 1u : 0u); }

private:
    uint8_t* out_;
    uint32_t acc_ = 0;
    unsigned n_ = 0;  // bits in acc_ (< 8 between calls)
    std::size_t bytes_ = 0;
};

// LSB-first bit reader over in[0..len); reads past the end give zero bits (sizes are
// checked before any read).
class BitReader {
public:
    BitReader(const uint8_t* in, std::size_t len) : in_(in), len_(len) {}
    uint32_t get(unsigned width) {
        uint32_t v = 0;
        for (unsigned b = 0; b < width; ++b, ++pos_) {
            const std::size_t i = pos_ >> 3;
            if (i < len_ && ((in_[i] >> (pos_ & 7u)) & 1u)) v |= 1u << b;
        }
        return v;
    }

private:
    const uint8_t* in_;
    std::size_t len_;
    std::size_t pos_ = 0;
};

// The descriptor of a batch: per sample field its predictor (0 previous, 1 linear) and width.
template <class L>
struct Descriptor {
    uint8_t predictor[L::kFields] = {};
    uint8_t width[L::kFields] = {};
    unsigned total_width() const {
        unsigned s = 0;
        for (std::size_t i = 0; i < L::kFields; ++i) s += width[i];
        return s;
    }
};

template <class L>
Descriptor<L> read_descriptor(const uint8_t* payload) {
    Descriptor<L> d;
    BitReader r(payload + L::kHeaderSize, L::kDescriptorSize);
    for (std::size_t i = 0; i < L::kFields; ++i) {
        if (i != L::kTimeField) d.predictor[i] = static_cast<uint8_t>(r.get(1));
        d.width[i] = static_cast<uint8_t>(code_width(r.get(kWidthCodeBits)));
    }
    return d;
}

// Payload size of a batch of `count` samples whose residual widths sum to `total_width` bits.
template <class L>
constexpr std::size_t payload_size(std::size_t count, unsigned total_width) {
    return L::kHeaderSize + L::kDescriptorSize + L::kFirstSize + ((count - 1) * total_width + 7) / 8;
}

// The payload length that the header and descriptor at payload[0..len) imply; 0 if they are
// invalid (count or decimation 0) or len is too short to hold them.
template <class L>
std::size_t implied_payload_size(const uint8_t* payload, std::size_t len) {
    if (len < L::kHeaderSize + L::kDescriptorSize) return 0;
    const uint8_t count = payload[L::kCountOffset];
    const uint8_t decimation = payload[L::kDecimationOffset];
    if (count == 0 || decimation == 0) return 0;
    return payload_size<L>(count, read_descriptor<L>(payload).total_width());
}

}  // namespace batch
}  // namespace proto
}  // namespace rfv
