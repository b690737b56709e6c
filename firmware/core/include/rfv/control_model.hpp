// The controller's model of the rolling RFV: Eqs. 53-57 of the paper with the parameter set of
// control_constants.hpp. The same expressions, in the same order of floating-point operations,
// as host/rfv/model/dynamics.py (_make_terms) and host/rfv/model/flatness.py, which are the
// model's definition; tests/control/test_firmware_model.py holds the two against each other.
// Conventions as there: F yawed by sigma, B pitched by alpha about x_F, SI units, radians.
#pragma once

namespace rfv {

// The parameter-only sub-expressions (rfv.model.dynamics.RollingConstants).
struct RollingModel {
    double R, L;       // wheel radius, half track [m]
    double W;          // (mB + 2 mW) g [N], Eq. 37
    double muR;        // mu_rr R [m], Eq. 36
    double mu_visc;    // bearing damping [N m s], Eq. 39
    double rr_eps;     // tanh smoothing speed [m/s], Eq. 36
    double CD;         // quadratic drag [kg/m], Eq. 41
    double mBh;        // mB h [kg m], Eq. 53
    double m_y;        // mB + 2 mW + 2 Ixw / R^2 [kg], Eq. 53
    double J0;         // 2 mW L^2 + 2 Iyw + 2 Ixw L^2 / R^2 [kg m^2], Eq. 53
    double Iy, Iz, Ix; // body moments about b [kg m^2]
    double dI;         // Iz - Iy [kg m^2], Eqs. 55-56
    double mBgh;       // mB g h [N m], Eq. 56
};

// The model of control_constants.hpp (parameter set 1).
RollingModel default_rolling_model();

// Eqs. 54-56: out = [yF_ddot, sigma_ddot, alpha_ddot] at pitch alpha [rad], forward speed v
// [m/s], yaw rate ds and pitch rate da [rad/s] under the F-frame inputs FyF [N], MxF, MzF [N m]
// and the thrust FzB [N] (which enters through the normal force, Eq. 37).
void rolling_accelerations(const RollingModel& m, double alpha, double v, double ds, double da,
                           double FyF, double MxF, double MzF, double FzB, double out[3]);

// Eq. 53: m_y [kg], J_sigma(alpha) [kg m^2], k = mB h cos(alpha) [kg m].
void reduced_mass(const RollingModel& m, double alpha, double* m_y, double* J_s, double* k);

// The state-dependent part of Eqs. 53-57, evaluated once per tick: the accelerations with zero
// F-frame inputs a0 = [yF_ddot, sigma_ddot, alpha_ddot], J_sigma(alpha), k = mB h cos(alpha),
// and sin/cos of alpha.
struct FreeMotion {
    double a0[3];
    double J_s, k;
    double sa, ca;
};
FreeMotion free_motion(const RollingModel& m, double alpha, double v, double ds, double da, double FzB);

// Eq. 57 from a FreeMotion: Mred(alpha) (zdd - a0) = [FyF, MzF, MxF].
void inputs_for(const RollingModel& m, const FreeMotion& fm, double sigma_dd, double alpha_dd, double yF_dd,
                double* MzF, double* MxF, double* FyF);

// Eq. 57 (rfv.model.flatness.flat_inputs): the inputs MzF, MxF [N m], FyF [N] that give the
// flat outputs sigma, alpha [rad], yF_dot [m/s] the second derivatives sigma_dd, alpha_dd
// [rad/s^2] and yF_dd [m/s^2] at the state (sigma_d, alpha_d [rad/s], yF_d) with thrust FzB.
void flat_inputs(const RollingModel& m, double sigma, double sigma_d, double sigma_dd, double alpha,
                 double alpha_d, double alpha_dd, double yF_d, double yF_dd, double FzB, double* MzF,
                 double* MxF, double* FyF);

}  // namespace rfv
