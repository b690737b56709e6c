// The closed loop of the firmware core: Reference frames from the host, the arming rules
// (rfv/arming.hpp), the controller and allocation (rfv/controller.hpp), the four ESC pulses.
// The core calls it from poll() (host frames) and tick() (one step per period).
//
// Reference in effect at a tick, from the newest Reference received at t0 (tau = now - t0,
// at most the link timeout): yF_dot + yF_ddot tau, alpha + alpha_dot tau + alpha_ddot tau^2 / 2
// (and alpha_dot + alpha_ddot tau), likewise sigma if the frame's sigma_absolute flag is set;
// otherwise the board integrates the reference yaw rate from the measured yaw at arming.
// Values beyond kRefLimits are clamped (reference_clamped). Before any Reference the reference is
// standing still (zero speed, rates and pitch, thrust limit 0).
#pragma once

#include <cstdint>

#include "rfv/arming.hpp"
#include "rfv/controller.hpp"
#include "rfv_protocol.hpp"

namespace rfv {

class ControlLoop {
public:
    void reset(uint32_t seed);
    void on_reference(const proto::Reference& r, uint64_t now_us);
    void host_frame(uint64_t now_us) { arming_.host_frame(now_us); }
    // ARM, DISARM, KILL: the Ack result.
    proto::AckResult command(proto::CommandCode code, uint8_t arg, bool contact, bool ins_ok, uint64_t now_us);
    void tick(uint64_t now_us, double period_s, const ControlMeas& m, bool contact, bool ins_fresh, bool ins_fault);

    void fill_status(uint64_t now_us, proto::ControlStatus* s);  // and restarts the saturation window
    bool take_changed() { return arming_.take_changed(); }
    void set_mode(uint8_t mode) { ctl_.set_mode(mode); }
    void stir(uint32_t v) { arming_.stir(v); }

    const Arming& arming() const { return arming_; }
    const ControlOut& out() const { return out_; }
    const ControlRef& ref() const { return ref_now_; }
    const uint16_t* pwm_us() const { return pwm_; }
    uint8_t mode() const { return ctl_.mode(); }

private:
    Controller ctl_;
    Arming arming_;
    ControlOut out_{};
    ControlRef ref_now_{};
    proto::Reference ref_{};
    bool have_ref_ = false;
    uint64_t ref_us_ = 0;
    double sigma_int_ = 0.0;     // integrated yaw reference [rad] (sigma_absolute clear)
    double ramp_from_ = 0.0;     // thrust when the ramp began [N]
    bool was_ramping_ = false;
    uint8_t ref_clamped_ = 0;    // reference_clamped bit of the newest Reference
    uint8_t sat_window_ = 0;     // saturation bits since the last ControlStatus
    uint32_t saturated_ticks_ = 0;
    uint16_t references_ = 0;
    uint16_t pwm_[4] = {1000, 1000, 1000, 1000};
};

}  // namespace rfv
