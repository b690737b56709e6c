#include "rfv/allocation.hpp"

#include <cmath>

#include "rfv/control_constants.hpp"
#include "rfv_protocol.hpp"

namespace rfv {

namespace {
namespace Bits = proto::ControlSaturation;

// Range [f_lo, f_hi] of the collective f along col (f <= cap) that keeps every rotor of
// m + f col in [0, Tmax]; false if empty.
bool collective_range(const double m[4], const double col[4], double cap, double* f_lo, double* f_hi) {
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

// What collective_range(m, col, cap) returns, without the range: it stops at the first rotor
// that empties the range, which only narrows rotor by rotor, so the answer is the same and the
// bisection below (about half of its steps land on infeasible points) is cheaper.
bool collective_feasible(const double m[4], const double col[4], double cap) {
    double lo = 0.0, hi = cap;
    for (int i = 0; i < 4; ++i) {
        const double a = -m[i] / col[i], b = (ctl::kRotorThrustMax - m[i]) / col[i];
        lo = a > lo ? a : lo;
        hi = b < hi ? b : hi;
        if (!(lo <= hi + 1e-12)) return false;
    }
    return true;
}

// Largest k in [0, 1] with m0 + k dm feasible (m0 feasible; the feasible set is an interval).
double largest_feasible(const double m0[4], const double dm[4], const double col[4], double cap) {
    double m[4];
    for (int i = 0; i < 4; ++i) m[i] = m0[i] + dm[i];
    if (collective_feasible(m, col, cap)) return 1.0;
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 30; ++it) {
        const double mid = 0.5 * (lo + hi);
        for (int i = 0; i < 4; ++i) m[i] = m0[i] + mid * dm[i];
        (collective_feasible(m, col, cap) ? lo : hi) = mid;
    }
    return lo;
}
}  // namespace

Allocation allocate(const double w[4], double cap) {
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
    // 1. the pitch moment, scaled only if it alone does not fit (rotor range and thrust cap)
    const double kx = largest_feasible(zero, tx, col, cap);
    if (kx < 1.0) out.saturation |= Bits::pitch_scaled;
    for (int i = 0; i < 4; ++i) tx[i] *= kx;
    // 2. the other moments, reduced by the largest common factor that still fits
    const double k = largest_feasible(tx, tyz, col, cap);
    if (k < 1.0) out.saturation |= Bits::yaw_reduced;
    for (int i = 0; i < 4; ++i) m[i] = tx[i] + k * tyz[i];
    // 3. the collective thrust, moved into its feasible range
    double f_lo, f_hi;
    collective_range(m, col, cap, &f_lo, &f_hi);
    if (f_hi < f_lo) f_hi = f_lo;  // rounding of the bisection only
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
        t = t < 0.0 ? 0.0 : (t > Tmax ? Tmax : t);  // rounding only
        out.thrust[i] = t;
    }
    for (int r = 0; r < 4; ++r) {
        double s = 0.0;
        for (int i = 0; i < 4; ++i) s += ctl::kEffect[r][i] * out.thrust[i];
        out.achieved[r] = s;
    }
    return out;
}

uint16_t esc_pulse_us(double thrust) {
    double t = thrust > 0.0 ? thrust : 0.0;
    if (t > ctl::kRotorThrustMax) t = ctl::kRotorThrustMax;
    const double u = std::sqrt(t / ctl::kKT) / ctl::kWMax;  // speed command in [0, 1]
    const int us = 1000 + int(std::floor(1000.0 * u + 0.5));
    return uint16_t(us > 2000 ? 2000 : us);
}

}  // namespace rfv
