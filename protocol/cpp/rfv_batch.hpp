// Batch messages (TelemetryBatch): consecutive samples under one header, compactly coded.
// Hand-written runtime; the layout constants (field offsets and widths, header offsets, time
// step) are generated into rfv_protocol.hpp as <Batch>Layout. The coding, byte for byte equal
// to host/rfv/protocol/batch.py (docs/protocol.md, "TelemetryBatch coding"):
//   header      first_index u32, t_first u32 (wide board time of the first sample), count u8,
//               decimation u8 (sample i has index first_index + i k)
//   descriptor  per sample field, LSB first: the time field a 4-bit width code; every other
//               field a predictor bit (0 previous sample, 1 linear extrapolation) then a 4-bit
//               width code (0..14 bits, 15 = 16 bits); padded to whole bytes
//   first       the first sample's payload without its time field
//   residuals   samples 1..count-1, sample-major, each field's zigzag residual in its width
// The time field is predicted k x kTimeStep on from the previous sample's wide time; every
// other field in its wire type's modular arithmetic, so the coding is lossless.
//
// Firmware use (one encoder, one RF packet budget):
//   rfv::proto::TelemetryBatchEncoder batch(max_rf_frame_bytes);
//   if (!batch.add(sample, index, k)) { send(buf, batch.finish(seq++, buf, sizeof buf));
//                                       batch.add(sample, index, k); }
// No heap, no exceptions, no hardware headers; C++17.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "rfv_frame.hpp"
#include "rfv_protocol.hpp"

namespace rfv {
namespace proto {

template <class L>
class BatchEncoder {
public:
    using Sample = typename L::Sample;
    static constexpr std::size_t kMinFrameSize = L::Header::kMinPayloadSize + kFrameOverhead;
    static constexpr std::size_t kMaxFrameSize = L::Header::kMaxPayloadSize + kFrameOverhead;

    explicit BatchEncoder(std::size_t frame_budget = kMaxFrameSize) { set_budget(frame_budget); }

    // Frame bytes (sync .. CRC) a batch may take, clamped to [kMinFrameSize, kMaxFrameSize]:
    // a one-sample batch is always accepted.
    void set_budget(std::size_t frame_bytes) {
        budget_ = frame_bytes < kMinFrameSize ? kMinFrameSize
                                              : (frame_bytes > kMaxFrameSize ? kMaxFrameSize : frame_bytes);
    }
    std::size_t budget() const { return budget_; }

    // Appends one sample with its sample index (telemetry periods since boot) and decimation
    // k >= 1. False (nothing appended) if the batch is full (budget or kMaxSamples), the sample
    // is not the next one (index first_index + count k with the same k), or its board time is
    // more than 32767 units off one step: finish() first, then add it again. *saturated (if
    // given) is whether a field of the sample saturated (its flags then carry the saturated bit,
    // as the Telemetry frame's would).
    bool add(const Sample& s, uint32_t index, uint8_t decimation = 1, bool* saturated = nullptr) {
        if (decimation == 0) return false;
        uint8_t* p = last_p_;
        bool sat = false;
        std::memset(p, 0, sizeof last_p_);
        encode(s, p, &sat);
        bool sat_t = false;
        last_t_ = static_cast<uint32_t>(
            detail::quantise_wrap(L::time_of(s), L::kTimeScale, 0, int64_t(1) << 32, &sat_t));
        last_sat_ = sat;
        last_index_ = index;
        last_decimation_ = decimation;
        return add_encoded(saturated);
    }

    // After add() returned false and finish(): starts the new batch with that refused sample,
    // without encoding it again (the same as add() with it; the firmware's hot path).
    bool add_last(bool* saturated = nullptr) { return add_encoded(saturated); }

    std::size_t count() const { return n_; }
    bool empty() const { return n_ == 0; }
    uint32_t first_index() const { return first_index_; }
    uint8_t decimation() const { return decimation_; }
    // Frame bytes finish() writes now (0 if empty).
    std::size_t frame_size() const { return n_ == 0 ? 0 : batch::payload_size<L>(n_, total_width_) + kFrameOverhead; }

private:
    // Appends the sample of the last add() (last_*).
    bool add_encoded(bool* saturated) {
        const uint8_t* p = last_p_;
        const uint32_t t = last_t_, index = last_index_;
        const uint8_t decimation = last_decimation_;
        const bool sat = last_sat_;
        uint16_t u[L::kFields];
        // the per-field loops unrolled (kBits and kOffset then constants): add() runs every tick
#pragma GCC unroll 16
        for (std::size_t i = 0; i < L::kFields; ++i) {
            u[i] = L::kBits[i] == 8 ? p[L::kOffset[i]] : detail::get_u16(p + L::kOffset[i]);
        }
        if (n_ == 0) {
            std::memcpy(u_[0], u, sizeof u);
            t_[0] = t;
            std::memcpy(first_, p, sizeof first_);
            first_index_ = index;
            decimation_ = decimation;
            n_ = 1;
            if (saturated != nullptr) *saturated = sat;
            return true;
        }
        if (n_ >= L::kMaxSamples || decimation != decimation_ ||
            index != first_index_ + uint32_t(n_) * uint32_t(decimation_)) {
            return false;
        }
        uint16_t zmax[L::kFields][2];
        std::memcpy(zmax, zmax_, sizeof zmax);
        uint16_t zs[2][L::kFields];  // this sample's zigzag residuals: previous, linear predictor
        const uint16_t* prev = u_[n_ - 1];
        const uint16_t* prev2 = n_ >= 2 ? u_[n_ - 2] : prev;
        bool grew = false;  // a largest residual grew: the choice of widths may change
#pragma GCC unroll 16
        for (std::size_t i = 0; i < L::kFields; ++i) {
            if (i == L::kTimeField) {
                const int64_t r = static_cast<int32_t>(t - t_[n_ - 1] - uint32_t(decimation_) * L::kTimeStep);
                if (r < -32768 || r > 32767) return false;
                const uint16_t z = static_cast<uint16_t>(batch::zigzag(static_cast<int32_t>(r)));
                if (z > zmax[i][0]) {
                    zmax[i][0] = zmax[i][1] = z;
                    grew = true;
                }
                zs[0][i] = zs[1][i] = z;
                continue;
            }
            const uint16_t z0 = residual_z(i, u[i], prev[i]);
            const uint16_t z1 = residual_z(i, u[i], static_cast<uint16_t>(2u * prev[i] - prev2[i]));
            if (z0 > zmax[i][0]) {
                zmax[i][0] = z0;
                grew = true;
            }
            if (z1 > zmax[i][1]) {
                zmax[i][1] = z1;
                grew = true;
            }
            zs[0][i] = z0;
            zs[1][i] = z1;
        }
        // The predictors and widths are a function of zmax (choose()): kept from the last add
        // unless a largest residual grew, so neither this check nor finish() recomputes them.
        uint8_t pred[L::kFields];
        uint8_t width[L::kFields];
        unsigned total = total_width_;
        if (grew) {
            choose(zmax, pred, width);
            total = 0;
            for (std::size_t i = 0; i < L::kFields; ++i) total += width[i];
        }
        if (batch::payload_size<L>(n_ + 1, total) + kFrameOverhead > budget_) return false;
        std::memcpy(z_[n_], zs, sizeof zs);
        std::memcpy(u_[n_], u, sizeof u);
        t_[n_] = t;
        std::memcpy(zmax_, zmax, sizeof zmax);
        if (grew) {
            std::memcpy(pred_, pred, sizeof pred);
            std::memcpy(width_, width, sizeof width);
            total_width_ = total;
        }
        ++n_;
        if (saturated != nullptr) *saturated = sat;
        return true;
    }

public:
    // Writes the batch as one frame with sequence number seq into out[0..cap) and empties the
    // encoder. Returns the frame length; 0 if empty or cap is too small (then nothing changes).
    std::size_t finish(uint8_t seq, uint8_t* out, std::size_t cap) {
        if (n_ == 0) return 0;
        const uint8_t* pred = pred_;  // choose(zmax_), kept by add()
        const uint8_t* width = width_;
        const std::size_t len = batch::payload_size<L>(n_, total_width_);
        if (cap < len + kFrameOverhead) return 0;
        uint8_t* p = out + kHeaderSize;  // every byte of it is written below (no memset)
        detail::put_u32(p + L::kFirstIndexOffset, first_index_);
        detail::put_u32(p + L::kTFirstOffset, t_[0]);
        p[L::kCountOffset] = static_cast<uint8_t>(n_);
        p[L::kDecimationOffset] = decimation_;
        batch::BitWriter d(p + L::kHeaderSize);
        for (std::size_t i = 0; i < L::kFields; ++i) {
            if (i != L::kTimeField) d.put(pred[i], 1);
            d.put(batch::width_code(width[i]), batch::kWidthCodeBits);
        }
        d.flush();
        uint8_t* first = p + L::kHeaderSize + L::kDescriptorSize;
        const std::size_t t_off = L::kOffset[L::kTimeField], t_len = L::kBits[L::kTimeField] / 8;
        std::memcpy(first, first_, t_off);
        std::memcpy(first + t_off, first_ + t_off + t_len, L::kSamplePayloadSize - t_off - t_len);
        // the residuals add() computed, with the chosen predictor, of the fields that have bits
        // (where in a sample's z_ row, and how wide): LSB first as BitWriter writes them, 16
        // bits stored at a time (every residual fits its width: no mask)
        uint8_t at[L::kFields], wl[L::kFields];
        std::size_t nl = 0;
        for (std::size_t i = 0; i < L::kFields; ++i) {
            if (width[i] == 0) continue;
            at[nl] = static_cast<uint8_t>(pred[i] * L::kFields + i);
            wl[nl++] = width[i];
        }
        uint8_t* r = first + L::kFirstSize;
        uint32_t acc = 0;
        unsigned bits = 0;  // < 16 between residuals
        for (std::size_t s = 1; s < n_; ++s) {
            const uint16_t* z = &z_[s][0][0];
            for (std::size_t j = 0; j < nl; ++j) {
                acc |= uint32_t(z[at[j]]) << bits;
                bits += wl[j];
                if (bits >= 16) {
                    detail::put_u16(r, static_cast<uint16_t>(acc));
                    r += 2;
                    acc >>= 16;
                    bits -= 16;
                }
            }
        }
        if (bits > 0) *r++ = static_cast<uint8_t>(acc);
        if (bits > 8) *r = static_cast<uint8_t>(acc >> 8);
        const std::size_t n = seal_frame(L::Header::kId, seq, len, out);
        clear();
        return n;
    }

    void clear() {
        n_ = 0;
        std::memset(zmax_, 0, sizeof zmax_);
        std::memset(pred_, 0, sizeof pred_);  // choose() of zmax_ all zero
        std::memset(width_, 0, sizeof width_);
        total_width_ = 0;
    }

private:
    // zigzag residual of value against prediction, in field i's modular arithmetic
    static uint16_t residual_z(std::size_t i, uint16_t value, uint16_t prediction) {
        int32_t r;
        if (L::kBits[i] == 8) {
            r = static_cast<int8_t>(static_cast<uint8_t>(value - prediction));
        } else {
            r = static_cast<int16_t>(static_cast<uint16_t>(value - prediction));
        }
        return static_cast<uint16_t>(batch::zigzag(r));
    }

    // Predictor (linear only where strictly narrower; never for the time field) and width.
    static void choose(const uint16_t (&zmax)[L::kFields][2], uint8_t* pred, uint8_t* width) {
        for (std::size_t i = 0; i < L::kFields; ++i) {
            const unsigned w0 = batch::coded_width(zmax[i][0]);
            const unsigned w1 = batch::coded_width(zmax[i][1]);
            const bool linear = i != L::kTimeField && w1 < w0;
            pred[i] = linear ? 1 : 0;
            width[i] = static_cast<uint8_t>(linear ? w1 : w0);
        }
    }

    uint16_t u_[L::kMaxSamples][L::kFields] = {};  // wire values (time field: see t_)
    // zigzag residuals of samples 1.. against the previous sample [0] and the linear
    // extrapolation [1] (the time field: its one residual in both)
    uint16_t z_[L::kMaxSamples][2][L::kFields] = {};
    uint32_t t_[L::kMaxSamples] = {};              // wide board time, time-field units
    uint8_t first_[L::kSamplePayloadSize] = {};    // the first sample's payload
    uint16_t zmax_[L::kFields][2] = {};            // largest zigzag residual per predictor
    uint8_t last_p_[L::kSamplePayloadSize] = {};  // the sample of the last add(), encoded
    uint32_t last_t_ = 0, last_index_ = 0;
    uint8_t last_decimation_ = 1;
    bool last_sat_ = false;
    uint32_t first_index_ = 0;
    uint8_t decimation_ = 1;
    std::size_t n_ = 0;
    std::size_t budget_ = kMaxFrameSize;
    uint8_t pred_[L::kFields] = {};   // choose(zmax_): predictor and width per field
    uint8_t width_[L::kFields] = {};
    unsigned total_width_ = 0;        // sum of width_
};

// Decodes a batch payload: calls f(index, wide_time, sample) for each sample in order (index
// first_index + i k modulo 2^32, wide_time in time-field units modulo 2^32, sample the decoded
// sample message). False (f never called) if len is not the length the payload implies.
template <class L, class F>
bool decode_batch(const uint8_t* payload, std::size_t len, F&& f) {
    if (len > L::Header::kMaxPayloadSize || batch::implied_payload_size<L>(payload, len) != len) return false;
    const std::size_t n = payload[L::kCountOffset];
    const uint32_t k = payload[L::kDecimationOffset];
    const uint32_t first_index = detail::get_u32(payload + L::kFirstIndexOffset);
    const batch::Descriptor<L> d = batch::read_descriptor<L>(payload);
    const uint8_t* first = payload + L::kHeaderSize + L::kDescriptorSize;
    const std::size_t t_off = L::kOffset[L::kTimeField], t_len = L::kBits[L::kTimeField] / 8;
    uint16_t prev[L::kFields] = {}, prev2[L::kFields] = {}, cur[L::kFields] = {};
    uint8_t p[L::kSamplePayloadSize] = {};
    std::memcpy(p, first, t_off);
    std::memcpy(p + t_off + t_len, first + t_off, L::kSamplePayloadSize - t_off - t_len);
    uint32_t t = detail::get_u32(payload + L::kTFirstOffset);
    batch::BitReader r(first + L::kFirstSize, len - L::kHeaderSize - L::kDescriptorSize - L::kFirstSize);
    for (std::size_t s = 0; s < n; ++s) {
        if (s == 0) {
            for (std::size_t i = 0; i < L::kFields; ++i) {
                cur[i] = L::kBits[i] == 8 ? p[L::kOffset[i]] : detail::get_u16(p + L::kOffset[i]);
            }
        } else {
            for (std::size_t i = 0; i < L::kFields; ++i) {
                const int32_t res = batch::unzigzag(r.get(d.width[i]));
                if (i == L::kTimeField) {
                    t = static_cast<uint32_t>(t + k * L::kTimeStep + static_cast<uint32_t>(res));
                    continue;
                }
                const uint16_t pr =
                    (d.predictor[i] && s >= 2) ? static_cast<uint16_t>(2u * prev[i] - prev2[i]) : prev[i];
                uint16_t v = static_cast<uint16_t>(pr + static_cast<uint16_t>(res));
                if (L::kBits[i] == 8) v = static_cast<uint8_t>(v);
                cur[i] = v;
            }
        }
        cur[L::kTimeField] = static_cast<uint16_t>(t);
        for (std::size_t i = 0; i < L::kFields; ++i) {
            if (L::kBits[i] == 8) {
                p[L::kOffset[i]] = static_cast<uint8_t>(cur[i]);
            } else {
                detail::put_u16(p + L::kOffset[i], cur[i]);
            }
        }
        typename L::Sample sample;
        decode(p, L::kSamplePayloadSize, &sample);
        f(first_index + uint32_t(s) * k, t, sample);
        std::memcpy(prev2, s >= 1 ? prev : cur, sizeof prev2);
        std::memcpy(prev, cur, sizeof prev);
    }
    return true;
}

using TelemetryBatchEncoder = BatchEncoder<TelemetryBatchLayout>;

}  // namespace proto
}  // namespace rfv
