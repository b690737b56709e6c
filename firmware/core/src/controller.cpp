#include "rfv/controller.hpp"

#include <cmath>

#include "rfv/control_constants.hpp"
#include "rfv_protocol.hpp"

namespace rfv {

namespace {
constexpr double kPi = 3.14159265358979323846;

double sat(double x) { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }

double wrap_pi(double a) {  // to [-pi, pi)
    const double t = std::fmod(a + kPi, 2.0 * kPi);
    return (t < 0.0 ? t + 2.0 * kPi : t) - kPi;
}
}  // namespace

Controller::Controller() : model_(default_rolling_model()) {}

void Controller::reset() {
    z_ = 0.0;
    FzB_prev_ = 0.0;
    for (double& t : thrust_prev_) t = 0.0;
}

void Controller::step(const ControlRef& r, const ControlMeas& m, double cap, double dt, bool active, ControlOut* o) {
    using namespace ctl;
    // errors and nominal desired accelerations
    const double e_v = r.yF_d - m.yF_d;
    const double e_s = wrap_pi(r.sigma - m.sigma), ed_s = r.sigma_d - m.sigma_d;
    const double e_a = r.alpha - m.alpha, ed_a = r.alpha_d - m.alpha_d;
    const double s[3] = {e_v + kLambda[0] * z_, ed_s + kLambda[1] * e_s, ed_a + kLambda[2] * e_a};
    double a[3] = {r.yF_dd + kLambda[0] * e_v, r.sigma_dd + kLambda[1] * ed_s, r.alpha_dd + kLambda[2] * ed_a};
    const FreeMotion fm = free_motion(model_, m.alpha, m.yF_d, m.sigma_d, m.alpha_d, FzB_prev_);
    const double* a0 = fm.a0;
    for (int i = 0; i < 3; ++i) {
        double K;
        double fb;
        if (mode_ == kSlidingMode) {
            double num = kF[i] + kEta[i];
            for (int j = 0; j < 3; ++j) num += kE[i][j] * std::fabs(a[j] - a0[j]);
            K = num / (1.0 - kE[i][i]);
            fb = K * sat(s[i] / kPhi[i]);
        } else {
            K = kEta[i];
            fb = kEta[i] / kPhi[i] * s[i];
        }
        o->s[i] = s[i];
        o->gain[i] = K;
        a[i] += fb;
    }
    // Eq. 57 at the measured state
    double MzF, MxF, FyF;
    inputs_for(model_, fm, a[1], a[2], a[0], &MzF, &MxF, &FyF);
    uint8_t satbits = 0;
    // thrust for FyF at this pitch
    const double sa = fm.sa, ca = fm.ca;
    double FzB = -FyF * sa / (sa * sa + kPitchEps * kPitchEps);
    if (FzB < 0.0) {
        FzB = 0.0;
        satbits |= proto::ControlSaturation::force_unreachable;
    }
    // FzB cos(a) <= unload share of the weight (the wheels keep their load), rotors, cap
    double lim = kThrustMax / (ca > 0.2 ? ca : 0.2);
    if (lim > 4.0 * kRotorThrustMax) lim = 4.0 * kRotorThrustMax;
    if (cap < lim) lim = cap;
    if (lim < 0.0) lim = 0.0;
    o->demand[0] = FyF;
    o->demand[1] = MxF;
    o->demand[2] = MzF;
    o->demand[3] = FzB;
    if (FzB > lim) {
        FzB = lim;
        satbits |= proto::ControlSaturation::thrust_limited;
    }
    const double wrench[4] = {FzB, MxF, sa * MzF, ca * MzF};
    Allocation al = allocate(wrench, lim);
    satbits |= al.saturation;
    if (!active) {
        for (double& t : al.thrust) t = 0.0;
        for (double& t : thrust_prev_) t = 0.0;
    } else {
        // rotor thrust slew limit
        const double step = kRotorThrustRate * dt;
        for (int i = 0; i < 4; ++i) {
            double d = al.thrust[i] - thrust_prev_[i];
            if (d > step || d < -step) {
                d = d > 0 ? step : -step;
                satbits |= proto::ControlSaturation::rotor_rate_limited;
            }
            al.thrust[i] = thrust_prev_[i] + d;
        }
        // the cap holds after the slew limit too (a rotor held up by its rate limit must not
        // keep the collective above a falling cap): scale every rotor down to it
        const double sum = al.thrust[0] + al.thrust[1] + al.thrust[2] + al.thrust[3];
        if (sum > lim && sum > 0.0) {
            for (double& t : al.thrust) t *= lim / sum;
            satbits |= proto::ControlSaturation::thrust_limited;
        }
        for (int i = 0; i < 4; ++i) thrust_prev_[i] = al.thrust[i];
    }
    double w[4] = {0, 0, 0, 0};
    for (int r2 = 0; r2 < 4; ++r2)
        for (int i = 0; i < 4; ++i) w[r2] += kEffect[r2][i] * al.thrust[i];
    // back to F: FyF = -FzB sin(a), MxF = MxB, MzF = sin(a) MyB + cos(a) MzB (Eq. 48)
    o->achieved[0] = -w[0] * sa;
    o->achieved[1] = w[1];
    o->achieved[2] = sa * w[2] + ca * w[3];
    o->achieved[3] = w[0];
    for (int i = 0; i < 4; ++i) o->thrust[i] = al.thrust[i];
    // anti-windup: integrate unless FyF is cut in the direction the speed error asks for
    if (active) {
        const double cut = FyF - o->achieved[0];
        const bool blocked = (e_v > 0.0 && cut > 1e-6) || (e_v < 0.0 && cut < -1e-6);
        if (!blocked) z_ += e_v * dt;
        const double zmax = kIntegralMax / kLambda[0];
        z_ = z_ > zmax ? zmax : (z_ < -zmax ? -zmax : z_);
        FzB_prev_ = w[0];
    } else {
        z_ = 0.0;
        FzB_prev_ = 0.0;
    }
    o->saturation = active ? satbits : 0;
}

}  // namespace rfv
