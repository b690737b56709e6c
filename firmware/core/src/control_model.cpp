#include "rfv/control_model.hpp"

#include <cmath>

#include "rfv/control_constants.hpp"

namespace rfv {

RollingModel default_rolling_model() {
    using namespace ctl;
    const double R = k_R, L = k_L;
    RollingModel m;
    m.R = R;
    m.L = L;
    m.W = (k_mB + 2.0 * k_mW) * k_g;
    m.muR = k_mu_rr * R;
    m.mu_visc = k_mu_visc;
    m.rr_eps = k_rr_eps;
    m.CD = k_CD;
    m.mBh = k_mB * k_h;
    m.m_y = k_mB + 2.0 * k_mW + 2.0 * k_Ixw / (R * R);
    m.J0 = 2.0 * k_mW * L * L + 2.0 * k_Iyw + 2.0 * k_Ixw * L * L / (R * R);
    m.Iy = k_Iy;
    m.Iz = k_Iz;
    m.Ix = k_Ix;
    m.dI = k_Iz - k_Iy;
    m.mBgh = k_mB * k_g * k_h;
    return m;
}

namespace {
struct Terms {
    double ydd, sdd, add, J_s, k, sa, ca;
};

Terms terms(const RollingModel& c, double alpha, double v, double ds, double da, double FyF, double MxF,
            double MzF, double FzB) {
    const double sa = std::sin(alpha), ca = std::cos(alpha);
    const double s2a = 2.0 * sa * ca;
    double FN = (c.W - FzB * ca) * 0.5;  // Eq. 37
    if (FN < 0.0) FN = 0.0;
    const double v1 = v + c.L * ds;  // forward speed of wheel 1's centre [m/s]
    const double v2 = v - c.L * ds;
    const double th1 = -v1 / c.R - da;  // Eq. 63
    const double th2 = -v2 / c.R - da;
    const double k_rr = c.muR * FN;  // Eq. 36
    const double M1 = k_rr * std::tanh(v1 / c.rr_eps) - c.mu_visc * th1;  // Eqs. 35-39
    const double M2 = k_rr * std::tanh(v2 / c.rr_eps) - c.mu_visc * th2;
    const double D_y = -c.CD * std::fabs(v) * v - (M1 + M2) / c.R;  // Eq. 52 with Eq. 41
    const double D_sigma = -c.L * (M1 - M2) / c.R;
    const double D_alpha = c.mu_visc * (th1 + th2);
    const double mhs = c.mBh * sa;
    const double J_s = c.Iy * sa * sa + c.Iz * ca * ca + c.J0;  // Eq. 53
    const double k = c.mBh * ca;
    const double f_y = FyF - mhs * (da * da + ds * ds) + D_y;          // Eq. 54
    const double f_s = MzF + c.dI * s2a * da * ds + mhs * ds * v + D_sigma;  // Eq. 55
    const double f_a = MxF + c.mBgh * sa - 0.5 * c.dI * s2a * ds * ds + D_alpha;  // Eq. 56
    const double det = c.m_y * c.Ix - k * k;
    return Terms{(c.Ix * f_y + k * f_a) / det, f_s / J_s, (c.m_y * f_a + k * f_y) / det, J_s, k, sa, ca};
}
}  // namespace

void rolling_accelerations(const RollingModel& m, double alpha, double v, double ds, double da, double FyF,
                           double MxF, double MzF, double FzB, double out[3]) {
    const Terms t = terms(m, alpha, v, ds, da, FyF, MxF, MzF, FzB);
    out[0] = t.ydd;
    out[1] = t.sdd;
    out[2] = t.add;
}

void reduced_mass(const RollingModel& m, double alpha, double* m_y, double* J_s, double* k) {
    const double sa = std::sin(alpha), ca = std::cos(alpha);
    *m_y = m.m_y;
    *J_s = m.Iy * sa * sa + m.Iz * ca * ca + m.J0;
    *k = m.mBh * ca;
}

FreeMotion free_motion(const RollingModel& m, double alpha, double v, double ds, double da, double FzB) {
    const Terms t = terms(m, alpha, v, ds, da, 0.0, 0.0, 0.0, FzB);
    FreeMotion f;
    f.a0[0] = t.ydd;
    f.a0[1] = t.sdd;
    f.a0[2] = t.add;
    f.J_s = t.J_s;
    f.k = t.k;
    f.sa = t.sa;
    f.ca = t.ca;
    return f;
}

void inputs_for(const RollingModel& m, const FreeMotion& fm, double sigma_dd, double alpha_dd, double yF_dd,
                double* MzF, double* MxF, double* FyF) {
    // Eq. 57: Mred(alpha) (zdd - a0) = [FyF, MzF, MxF], a0 the accelerations with zero inputs
    const double dy = yF_dd - fm.a0[0], ds = sigma_dd - fm.a0[1], da = alpha_dd - fm.a0[2];
    *FyF = m.m_y * dy - fm.k * da;
    *MzF = fm.J_s * ds;
    *MxF = m.Ix * da - fm.k * dy;
}

void flat_inputs(const RollingModel& m, double /*sigma*/, double sigma_d, double sigma_dd, double alpha,
                 double alpha_d, double alpha_dd, double yF_d, double yF_dd, double FzB, double* MzF,
                 double* MxF, double* FyF) {
    inputs_for(m, free_motion(m, alpha, yF_d, sigma_d, alpha_d, FzB), sigma_dd, alpha_dd, yF_dd, MzF, MxF, FyF);
}

}  // namespace rfv
