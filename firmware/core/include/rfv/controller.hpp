// Tracking controller of the flat outputs (paper Sec. 3 and Sec. 6.1): flatness feed-forward
// (Eq. 57 through rfv/control_model.hpp) plus sliding-mode feedback on each output, gains from
// the coefficient bounds (control_constants.hpp kF, kE: host/rfv/control/gains.py), boundary
// layer, input limits, anti-windup; then the allocation (rfv/allocation.hpp) and the rotor
// thrust slew limit.
//
// Channels (index 0, 1, 2) and their sliding variables, e = reference - measured:
//   yF_dot (input FyF, Eq. 54):  s0 = e_v + lambda0 z,  z = integral of e_v (anti-windup below)
//   sigma  (input MzF, Eq. 55):  s1 = e_sigma_dot + lambda1 e_sigma   (e_sigma wrapped to +-pi)
//   alpha  (input MxF, Eq. 56):  s2 = e_alpha_dot + lambda2 e_alpha
// Desired accelerations a_i = ref_dd_i + lambda_i e_dot_i (for yF_dot: ref_d + lambda0 e_v) plus
//   sliding mode:  K_i sat(s_i / phi_i),  K_i = (F_i + sum_j E_ij |a_j - a0_j| + eta_i) / (1 - E_ii)
//   PD baseline:   (eta_i / phi_i) s_i    (the same law with the coefficient bounds ignored)
// and the inputs are Eq. 57 at the measured state with these accelerations. The thrust that gives
// FyF at the measured pitch is FzB = -FyF sin(a) / (sin(a)^2 + eps^2) (FyF = -FzB sin(a), paper
// Eq. 48 with the thrust along z_B; eps regularises alpha -> 0), limited to [0, cap]. The moments
// go to the body as [MxF, sin(a) MzF, cos(a) MzF] (MyF = 0: the ground takes MyF).
// Anti-windup: z integrates only while the achieved FyF is not cut in the direction e_v asks
// for, and |lambda0 z| <= kIntegralMax.
#pragma once

#include <cstdint>

#include "rfv/allocation.hpp"
#include "rfv/control_model.hpp"

namespace rfv {

struct ControlRef {
    double yF_d, yF_dd;                 // [m/s], [m/s^2]
    double sigma, sigma_d, sigma_dd;    // [rad], [rad/s], [rad/s^2]
    double alpha, alpha_d, alpha_dd;
};

struct ControlMeas {
    double sigma, alpha;        // [rad]
    double yF_d;                // [m/s] (Eq. 61)
    double sigma_d, alpha_d;    // [rad/s] (Eq. 58)
};

struct ControlOut {
    double demand[4];    // FyF [N], MxF, MzF [N m], FzB [N] the feedback law asked for
    double achieved[4];  // the same after limits and allocation
    double thrust[4];    // rotor thrusts [N]
    double s[3];         // sliding variables
    double gain[3];      // switching gains K_i of this tick
    uint8_t saturation;  // proto::ControlSaturation bits
};

class Controller {
public:
    enum Mode : uint8_t { kSlidingMode = 0, kPdBaseline = 1 };

    Controller();
    void reset();
    void set_mode(uint8_t mode) { mode_ = mode == kPdBaseline ? kPdBaseline : kSlidingMode; }
    uint8_t mode() const { return mode_; }

    // One tick of dt [s]. thrust_cap [N]: largest FzB (0: no thrust). active: the outputs drive
    // the ESCs (armed); when not, the integrator and the slew-limit memory are cleared and the
    // thrusts are zero (the law is still evaluated; the control loop does not call step at all
    // while disarmed).
    void step(const ControlRef& r, const ControlMeas& m, double thrust_cap, double dt, bool active, ControlOut* out);

private:
    RollingModel model_;
    uint8_t mode_ = kSlidingMode;
    double z_ = 0.0;          // integral of the yF_dot error [m]
    double FzB_prev_ = 0.0;   // thrust of the last tick [N] (normal force in a0, Eq. 37)
    double thrust_prev_[4] = {0, 0, 0, 0};
};

}  // namespace rfv
