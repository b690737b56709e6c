// 64-bit integers to double through the FPU's 32-bit conversions, with the same result as the
// compiler's conversion. The Cortex-M7's FPv5 converts a 32-bit integer to double in one
// instruction (VCVT) but has no 64-bit conversion: for double(int64_t) the compiler calls
// libgcc's software routine (__aeabi_l2d, __aeabi_ul2d: with its normalisation and rounding some
// 60 to 100 instructions). Every integer of magnitude up to 2^53 is a double, so hi * 2^32 + lo
// (each half converted exactly, the product exact, the sum exact, fused or not) is that double;
// beyond 2^53 the plain conversion gives its rounding. The core's time stamps [us, ns] and
// encoder counts stay far below 2^53 (2^53 ns is 104 days).
#pragma once

#include <cstdint>

namespace rfv {

inline double exact_double(int64_t v) {
    constexpr int64_t kExact = int64_t(1) << 53;
    if (v < -kExact || v > kExact) return static_cast<double>(v);
    return static_cast<double>(static_cast<int32_t>(v >> 32)) * 4294967296.0 +
           static_cast<double>(static_cast<uint32_t>(v));
}

inline double exact_double(uint64_t v) {
    if (v > (uint64_t(1) << 53)) return static_cast<double>(v);
    return static_cast<double>(static_cast<uint32_t>(v >> 32)) * 4294967296.0 +
           static_cast<double>(static_cast<uint32_t>(v));
}

}  // namespace rfv
