// exact_double: the FPU's 32-bit conversions give, bit for bit, the compiler's conversion of a
// 64-bit integer to double, on seeded random values of every magnitude (the 32-bit path below
// 2^53, the plain conversion beyond) and on the boundaries.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "rfv/exact_double.hpp"

using namespace rfv;

namespace {
template <class T>
bool same_bits(T v) {
    const double a = exact_double(v), b = static_cast<double>(v);
    return std::memcmp(&a, &b, sizeof a) == 0;
}
}  // namespace

TEST_CASE("exact_double equals the conversion of int64_t and uint64_t bit for bit") {
    std::vector<int64_t> s = {0,
                              1,
                              -1,
                              std::numeric_limits<int64_t>::min(),
                              std::numeric_limits<int64_t>::max(),
                              int64_t(1) << 32,
                              (int64_t(1) << 32) - 1,
                              -(int64_t(1) << 32)};
    for (int64_t e : {int64_t(1) << 53, int64_t(1) << 54}) {
        for (int64_t d = -3; d <= 3; ++d) {
            s.push_back(e + d);
            s.push_back(-e + d);
        }
    }
    for (int64_t v : s) {
        CHECK(same_bits(v));
        CHECK(same_bits(static_cast<uint64_t>(v)));
    }
    std::mt19937_64 rng(20261218);
    int n = 0;
    for (int bits = 1; bits <= 64; ++bits) {
        for (int k = 0; k < 2000; ++k) {
            const uint64_t u = bits == 64 ? rng() : rng() & ((uint64_t(1) << bits) - 1);
            REQUIRE(same_bits(u));
            REQUIRE(same_bits(static_cast<int64_t>(u)));
            REQUIRE(same_bits(-static_cast<int64_t>(u >> 1)));
            ++n;
        }
    }
    CHECK(n == 128000);
}
