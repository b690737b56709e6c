// Eqs. 58, 61, 62 and the attitude contract, against hand-computed cases (gamma = 0 and gamma != 0).
#include <catch2/catch.hpp>
#include <cmath>

#include "rfv/estimator.hpp"

using namespace rfv;

static const double kPi = 3.14159265358979323846;

TEST_CASE("Eq. 58 on flat ground: omega = [alpha_dot, sigma_dot sin a, sigma_dot cos a]") {
    // alpha = 0.3, sigma_dot = 2, alpha_dot = 0.5: omega = [0.5, 2 sin 0.3, 2 cos 0.3]
    const Euler e{1.0, 0.0, 0.3};
    const Vec3 w{{0.5, 0.5910404133226791, 1.910672978251212}};
    const EulerRates r = euler_rates(e, w);
    CHECK(r.sigma_dot == Approx(2.0).margin(1e-12));
    CHECK(r.alpha_dot == Approx(0.5).margin(1e-12));
    CHECK(r.gamma_dot == Approx(0.0).margin(1e-12));
}

TEST_CASE("Eq. 58 with gamma != 0 inverts the z-y-x rate relation") {
    // gamma = 0.2, alpha = 0.3, sigma_dot = 2, gamma_dot = 0.1, alpha_dot = 0.5:
    // w_x = a_dot - s_g s_dot, w_y = c_a g_dot + s_a c_g s_dot, w_z = -s_a g_dot + c_a c_g s_dot
    const Euler e{0.0, 0.2, 0.3};
    const Vec3 w{{0.10266133840987757, 0.6747926041635917, 1.8430347065022645}};
    const EulerRates r = euler_rates(e, w);
    CHECK(r.sigma_dot == Approx(2.0).margin(1e-12));
    CHECK(r.gamma_dot == Approx(0.1).margin(1e-12));
    CHECK(r.alpha_dot == Approx(0.5).margin(1e-12));
    // Using the flat formula here would be wrong by tens of percent: the gamma terms matter.
    CHECK(std::fabs(w.v[0] - r.alpha_dot) > 0.39);
}

TEST_CASE("Eq. 61: yF_dot = -R (w_x + (theta1_dot + theta2_dot) / 2)") {
    // R = 0.127, w_x = 0.1, theta1_dot = -10, theta2_dot = -8: -0.127 (0.1 - 9) = 1.1303
    CHECK(forward_speed(0.127, 0.1, -10.0, -8.0) == Approx(1.1303).epsilon(1e-12));
    CHECK(forward_speed(0.127, 0.0, 0.0, 0.0) == Approx(0.0).margin(1e-15));
}

TEST_CASE("Eq. 62: sigma_dot_odom = -R (theta1_dot - theta2_dot) / (2 L cos gamma)") {
    // R = 0.127, L = 0.165, gamma = 0.2: 0.254 / (0.33 cos 0.2) = 0.78535171...
    CHECK(yaw_rate_odometry(0.127, 0.165, 0.2, -10.0, -8.0) == Approx(0.7853517170153422).epsilon(1e-12));
    // gamma = 0: 0.254 / 0.33
    CHECK(yaw_rate_odometry(0.127, 0.165, 0.0, -10.0, -8.0) == Approx(0.254 / 0.33).epsilon(1e-12));
}

TEST_CASE("Euler angles round-trip through C_IB = Cx(a) Cy(g) Cz(s)") {
    const Mat3 c = mul(rot_x(0.7), mul(rot_y(-0.15), rot_z(2.5)));
    const Euler e = euler_from_c_ib(c);
    CHECK(e.sigma == Approx(2.5).margin(1e-12));
    CHECK(e.gamma == Approx(-0.15).margin(1e-12));
    CHECK(e.alpha == Approx(0.7).margin(1e-12));
}

static const float kDefaultMount[9] = {0, 1, 0, 1, 0, 0, 0, 0, -1};
// Sensor yawed 90 degrees on the body: x_S along the axle x_B, y_S = -y_B, z_S = -z_B.
static const float kYawedMount[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};

TEST_CASE("VN-100 attitude with the default mounting (docs/conventions.md)") {
    const Mat3 m = from_row_major(kDefaultMount);
    const float zero[3] = {0, 0, 0};
    SECTION("yaw 0: sensor x (= y_B, forward) points North = y_I: sigma = 0") {
        const Attitude a = attitude_from_vn100(m, 0.f, 0.f, 0.f, zero);
        CHECK(a.e.sigma == Approx(0).margin(1e-9));
        CHECK(a.e.gamma == Approx(0).margin(1e-9));
        CHECK(a.e.alpha == Approx(0).margin(1e-9));
    }
    SECTION("yaw 90 deg: forward points East = x_I, i.e. y_B = x_I: sigma = -pi/2") {
        const Attitude a = attitude_from_vn100(m, 90.f, 0.f, 0.f, zero);
        CHECK(a.e.sigma == Approx(-kPi / 2).margin(1e-7));
    }
    SECTION("pitch +10 deg (nose up): forward y_B tilts up: alpha = +10 deg") {
        const Attitude a = attitude_from_vn100(m, 0.f, 10.f, 0.f, zero);
        CHECK(a.e.alpha == Approx(10 * kPi / 180).margin(1e-7));
        CHECK(a.e.gamma == Approx(0).margin(1e-7));
    }
    SECTION("roll +10 deg (right side down): the axle x_B = y_S dips: gamma = +10 deg") {
        const Attitude a = attitude_from_vn100(m, 0.f, 0.f, 10.f, zero);
        CHECK(a.e.gamma == Approx(10 * kPi / 180).margin(1e-7));
        CHECK(a.e.alpha == Approx(0).margin(1e-7));
    }
    SECTION("gyro: omega^B = M omega^S = [q, p, -r]") {
        const float rate[3] = {0.1f, 0.2f, 0.3f};
        const Attitude a = attitude_from_vn100(m, 0.f, 0.f, 0.f, rate);
        CHECK(a.w.v[0] == Approx(0.2).epsilon(1e-6));
        CHECK(a.w.v[1] == Approx(0.1).epsilon(1e-6));
        CHECK(a.w.v[2] == Approx(-0.3).epsilon(1e-6));
        // level: sigma_dot = w_z, alpha_dot = w_x (Eq. 58 at alpha = gamma = 0)
        CHECK(a.rates.sigma_dot == Approx(-0.3).epsilon(1e-6));
        CHECK(a.rates.alpha_dot == Approx(0.2).epsilon(1e-6));
    }
}

TEST_CASE("VN-100 attitude with a non-default mounting (sensor yawed 90 deg on the body)") {
    const Mat3 m = from_row_major(kYawedMount);
    const float rate[3] = {0.1f, 0.2f, 0.3f};
    // yaw 0: x_S = x_B points North = y_I; x_B in I is row 0 of Cz(sigma) = [c, s, 0]: sigma = +pi/2
    const Attitude a = attitude_from_vn100(m, 0.f, 0.f, 0.f, rate);
    CHECK(a.e.sigma == Approx(kPi / 2).margin(1e-7));
    CHECK(a.e.alpha == Approx(0).margin(1e-7));
    CHECK(a.e.gamma == Approx(0).margin(1e-7));
    CHECK(a.w.v[0] == Approx(0.1).epsilon(1e-6));
    CHECK(a.w.v[1] == Approx(-0.2).epsilon(1e-6));
    CHECK(a.w.v[2] == Approx(-0.3).epsilon(1e-6));
    // pitch +10 deg now tilts the axle (x_S = x_B) up: right end... gamma = -10 deg
    const float zero[3] = {0, 0, 0};
    const Attitude b = attitude_from_vn100(m, 0.f, 10.f, 0.f, zero);
    CHECK(b.e.gamma == Approx(-10 * kPi / 180).margin(1e-7));
}
