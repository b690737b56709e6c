// Control allocation (as PX4's multirotor mixer): the body wrench [FzB, MxB, MyB, MzB] (paper
// Eq. 5) to four rotor thrusts through the pseudo-inverse of the airframe's effectiveness matrix
// (control_constants.hpp kAlloc = pinv(kEffect), generated from host/rfv/control/airframe.toml),
// with saturation handling in this priority:
//   1. the pitch moment MxB (it holds alpha, the vehicle's balance): scaled down only if it alone
//      cannot be produced with every rotor in [0, T_max] and a collective thrust <= thrust_cap;
//   2. the other moments MyB, MzB (yaw): reduced by the largest common factor that still fits;
//   3. the collective thrust FzB: moved to the nearest value that keeps every rotor in
//      [0, T_max], never above thrust_cap (thrust_cap = 0 gives zero thrust: no moments either,
//      as rotors cannot pull).
#pragma once

#include <cstdint>

namespace rfv {

struct Allocation {
    double thrust[4];    // rotor thrusts [N], each in [0, kRotorThrustMax]
    double achieved[4];  // the wrench they produce, kEffect @ thrust: FzB [N], MxB, MyB, MzB [N m]
    uint8_t saturation;  // proto::ControlSaturation bits
};

// thrust_cap [N]: largest collective thrust allowed (>= 0).
Allocation allocate(const double wrench[4], double thrust_cap);

// ESC pulse [us] for a rotor thrust [N]: the ESC map of airframe.toml (rotor speed linear in the
// command, T = kT w^2), rounded to 1 us, 1000..2000.
uint16_t esc_pulse_us(double thrust);

}  // namespace rfv
