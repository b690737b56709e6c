// Control allocation: the saturation bisection that stops a feasibility check at the first rotor
// that empties the collective's range gives, bit for bit, the thrusts, wrench and saturation bits
// of the bisection that checks every rotor (the reference below), on seeded random wrenches and
// thrust caps that saturate in every way.
#include <catch2/catch.hpp>
#include <cstring>
#include <random>

#include "rfv/allocation.hpp"
#include "rfv/control_constants.hpp"
#include "rfv_protocol.hpp"

using namespace rfv;

namespace {
namespace Bits = proto::ControlSaturation;

bool ref_range(const double m[4], const double col[4], double cap, double* f_lo, double* f_hi) {
    double lo = 0.0, hi = cap;
    for (int i = 0; i < 4; ++i) {
        const double a = -m[i] / col[i], b = (ctl::kRotorThrustMax - m[i]) / col[i];
        lo = a > lo ? a : lo;
        hi = b < hi ? b : hi;
    }
    *f_lo = lo;
    *f_hi = hi;
    return lo <= hi + 1e-12;
}

double ref_largest(const double m0[4], const double dm[4], const double col[4], double cap) {
    double m[4], lo_f, hi_f;
    for (int i = 0; i < 4; ++i) m[i] = m0[i] + dm[i];
    if (ref_range(m, col, cap, &lo_f, &hi_f)) return 1.0;
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 30; ++it) {
        const double mid = 0.5 * (lo + hi);
        for (int i = 0; i < 4; ++i) m[i] = m0[i] + mid * dm[i];
        (ref_range(m, col, cap, &lo_f, &hi_f) ? lo : hi) = mid;
    }
    return lo;
}

Allocation ref_allocate(const double w[4], double cap) {
    const auto& A = ctl::kAlloc;
    const double Tmax = ctl::kRotorThrustMax;
    Allocation out{};
    if (!(cap > 0.0)) cap = 0.0;
    double tx[4], tyz[4], m[4], col[4];
    const double zero[4] = {0, 0, 0, 0};
    for (int i = 0; i < 4; ++i) {
        col[i] = A[i][0];
        tx[i] = A[i][1] * w[1];
        tyz[i] = A[i][2] * w[2] + A[i][3] * w[3];
    }
    const double kx = ref_largest(zero, tx, col, cap);
    if (kx < 1.0) out.saturation |= Bits::pitch_scaled;
    for (int i = 0; i < 4; ++i) tx[i] *= kx;
    const double k = ref_largest(tx, tyz, col, cap);
    if (k < 1.0) out.saturation |= Bits::yaw_reduced;
    for (int i = 0; i < 4; ++i) m[i] = tx[i] + k * tyz[i];
    double f_lo, f_hi;
    ref_range(m, col, cap, &f_lo, &f_hi);
    if (f_hi < f_lo) f_hi = f_lo;
    double f = w[0];
    if (f < f_lo) {
        f = f_lo;
        out.saturation |= Bits::rotor_low;
    } else if (f > f_hi) {
        f = f_hi;
        out.saturation |= (w[0] > cap) ? Bits::thrust_limited : Bits::rotor_high;
    }
    for (int i = 0; i < 4; ++i) {
        double t = m[i] + f * col[i];
        t = t < 0.0 ? 0.0 : (t > Tmax ? Tmax : t);
        out.thrust[i] = t;
    }
    for (int r = 0; r < 4; ++r) {
        double s = 0.0;
        for (int i = 0; i < 4; ++i) s += ctl::kEffect[r][i] * out.thrust[i];
        out.achieved[r] = s;
    }
    return out;
}
}  // namespace

TEST_CASE("allocate: the bisection's early stop gives the full check's result bit for bit") {
    std::mt19937 rng(20261217);
    std::uniform_real_distribution<double> fz(-5.0, 40.0), mx(-4.0, 4.0), myz(-1.5, 1.5), cap(-1.0, 35.0);
    int saturated[2] = {0, 0}, compared = 0;
    for (int n = 0; n < 200000; ++n) {
        const double scale = (n % 4 == 0) ? 0.05 : (n % 4 == 1 ? 0.5 : 1.0);
        const double w[4] = {fz(rng), scale * mx(rng), scale * myz(rng), scale * 0.2 * myz(rng)};
        const double c = (n % 7 == 0) ? 0.0 : cap(rng);
        const Allocation a = allocate(w, c), r = ref_allocate(w, c);
        REQUIRE(std::memcmp(a.thrust, r.thrust, sizeof a.thrust) == 0);
        REQUIRE(std::memcmp(a.achieved, r.achieved, sizeof a.achieved) == 0);
        REQUIRE(a.saturation == r.saturation);
        saturated[0] += (a.saturation & Bits::pitch_scaled) != 0;
        saturated[1] += (a.saturation & Bits::yaw_reduced) != 0;
        ++compared;
    }
    CHECK(compared == 200000);
    // both bisections ran often (pitch scaled, yaw reduced), not only the unsaturated case
    CHECK(saturated[0] > 20000);
    CHECK(saturated[1] > 20000);
}
