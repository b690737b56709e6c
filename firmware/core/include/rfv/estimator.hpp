// Attitude and rate estimator: VN-100 sample -> sigma, gamma, alpha, omega_IB^B (attitude contract,
// docs/conventions.md "Sensors"), then the paper's Sec. 4 equations:
//   Eq. 58  sigma_dot, alpha_dot (and gamma_dot) from omega_IB^B with the ground angle gamma
//   Eq. 61  yF_dot = -R (omega_x + (theta1_dot + theta2_dot) / 2)          (independent of gamma)
//   Eq. 62  sigma_dot_odom = -R (theta1_dot - theta2_dot) / (2 L cos gamma)
// Passive rotation matrices: r^B = C_IB r^I, C_IB = Cx(alpha) Cy(gamma) Cz(sigma).
#pragma once

#include <cstdint>

namespace rfv {

struct Mat3 {
    double m[3][3];
};

struct Vec3 {
    double v[3];
};

Mat3 mul(const Mat3& a, const Mat3& b);
Vec3 mul(const Mat3& a, const Vec3& x);
Mat3 from_row_major(const float* m9);

// Elementary passive rotations of the conventions.
Mat3 rot_x(double a);
Mat3 rot_y(double a);
Mat3 rot_z(double a);

// T: r^I = T r^N (East-North-Up from North-East-Down), symmetric and its own inverse. THE one place
// where the VN-100's z-down navigation frame becomes the z-up inertial frame I.
Mat3 enu_from_ned();

// C_NS: r^S = C_NS r^N from the VN-100's yaw, pitch, roll (3-2-1, radians): Cx(roll) Cy(pitch) Cz(yaw).
Mat3 sensor_from_ned(double yaw, double pitch, double roll);

struct Euler {
    double sigma, gamma, alpha;  // [rad]
};

// sigma, gamma, alpha from C_IB = Cx(alpha) Cy(gamma) Cz(sigma):
//   C_IB[0][2] = -sin(gamma), C_IB[0][1] / C_IB[0][0] = tan(sigma), C_IB[1][2] / C_IB[2][2] = tan(alpha).
Euler euler_from_c_ib(const Mat3& c_ib);

struct EulerRates {
    double sigma_dot, gamma_dot, alpha_dot;  // [rad/s]
};

// Eq. 58: inverse of omega_IB^B = [alpha_dot - s_g sigma_dot,
//                                  c_a gamma_dot + s_a c_g sigma_dot,
//                                  -s_a gamma_dot + c_a c_g sigma_dot]
// (z(sigma), y(gamma), x(alpha) sequence):
//   sigma_dot = (s_a w_y + c_a w_z) / c_g,  gamma_dot = c_a w_y - s_a w_z,
//   alpha_dot = w_x + tan(g) (s_a w_y + c_a w_z).
EulerRates euler_rates(const Euler& e, const Vec3& w_ib_b);

// Eq. 61 [m/s].
double forward_speed(double R, double w_x, double theta1_dot, double theta2_dot);

// Eq. 62 [rad/s]: from Eq. 60, yF_dot = -R (w_x + theta_p_dot) -/+ L cos(gamma) sigma_dot (upper sign
// wheel 1), equated for both wheels.
double yaw_rate_odometry(double R, double L, double gamma, double theta1_dot, double theta2_dot);

// Everything the core derives from one INS sample.
struct Attitude {
    Euler e;
    Vec3 w;          // omega_IB^B [rad/s]
    EulerRates rates;
};

// From the VN-100's yaw/pitch/roll [deg] and its gyro rates in S [rad/s], with the mounting
// M = C_SB (r^B = M r^S): C_IB = M C_NS T, omega_IB^B = M omega^S, then Eq. 58.
Attitude attitude_from_vn100(const Mat3& mount, float yaw_deg, float pitch_deg, float roll_deg,
                             const float rate_s[3]);

}  // namespace rfv
