// ESC outputs of the NUCLEO-F767ZI: TIM1 CH1..CH4 (pins.hpp kEsc), 400 Hz PWM, the pulse widths
// the core's control loop computes every tick (rfv::ControlLoop::pwm_us, 1000 us while disarmed).
#pragma once

#include <cstdint>

namespace board {

// Configures TIM1 and its pins; outputs 1000 us (zero throttle) from the first frame on.
void esc_init();

// Pulse widths [us] for the next frames (clamped to 1000..2000; the preload registers take
// them at the next update event, so a frame is never cut short).
void esc_write(const uint16_t pulse_us[4]);

}  // namespace board
