#include "rfv/control_loop.hpp"

#include <cmath>

#include "rfv/control_constants.hpp"
#include "rfv/exact_double.hpp"

namespace rfv {

namespace {
double clamp(double v, double lim, uint8_t* flag) {
    if (v > lim) {
        *flag = proto::ControlSaturation::reference_clamped;
        return lim;
    }
    if (v < -lim) {
        *flag = proto::ControlSaturation::reference_clamped;
        return -lim;
    }
    return v;
}
}  // namespace

void ControlLoop::reset(uint32_t seed) {
    ctl_.reset();
    arming_.reset(seed);
    out_ = ControlOut{};
    ref_now_ = ControlRef{};
    ref_ = proto::Reference{};
    have_ref_ = false;
    ref_us_ = 0;
    sigma_int_ = 0.0;
    ramp_from_ = 0.0;
    was_ramping_ = false;
    ref_clamped_ = sat_window_ = 0;
    saturated_ticks_ = 0;
    references_ = 0;
    for (uint16_t& p : pwm_) p = 1000;
}

void ControlLoop::on_reference(const proto::Reference& r, uint64_t now_us) {
    const double* L = ctl::kRefLimits;
    ref_ = r;
    uint8_t f = 0;
    ref_.yF_dot = clamp(r.yF_dot, L[0], &f);
    ref_.yF_ddot = clamp(r.yF_ddot, L[1], &f);
    ref_.sigma_dot = clamp(r.sigma_dot, L[2], &f);
    ref_.sigma_ddot = clamp(r.sigma_ddot, L[3], &f);
    ref_.alpha = clamp(r.alpha, L[4], &f);
    ref_.alpha_dot = clamp(r.alpha_dot, L[5], &f);
    ref_.alpha_ddot = clamp(r.alpha_ddot, L[6], &f);
    ref_clamped_ = f;
    have_ref_ = true;
    ref_us_ = now_us;
    ++references_;
    arming_.host_frame(now_us);
}

proto::AckResult ControlLoop::command(proto::CommandCode code, uint8_t arg, bool contact, bool ins_ok, uint64_t now_us) {
    switch (code) {
        case proto::CommandCode::ARM: {
            const bool thrust_zero = !have_ref_ || ref_.thrust_limit == 0.0;
            const proto::AckResult r = arming_.arm(arg, contact, ins_ok, thrust_zero, now_us);
            if (r == proto::AckResult::OK) ctl_.reset();
            return r;
        }
        case proto::CommandCode::DISARM:
            if (arg != 0) return proto::AckResult::BAD_ARGUMENT;
            arming_.disarm(now_us);
            return proto::AckResult::OK;
        case proto::CommandCode::KILL:
            arming_.kill();  // whatever the argument: a kill is never refused
            for (uint16_t& p : pwm_) p = 1000;
            return proto::AckResult::OK;
        default:
            return proto::AckResult::UNKNOWN_COMMAND;
    }
}

void ControlLoop::tick(uint64_t now_us, double dt, const ControlMeas& m, bool contact, bool fresh, bool ins_fault) {
    const bool was_armed = arming_.armed();
    const double ramp = arming_.tick(now_us, contact, fresh, ins_fault);
    const bool armed = arming_.armed();
    // reference in effect now
    double tau = have_ref_ ? exact_double(now_us - ref_us_) * 1e-6 : 0.0;
    const double tmax = ctl::kLinkTimeoutUs * 1e-6;
    if (tau > tmax) tau = tmax;
    ControlRef r;
    r.yF_d = ref_.yF_dot + ref_.yF_ddot * tau;
    r.yF_dd = ref_.yF_ddot;
    r.alpha = ref_.alpha + ref_.alpha_dot * tau + 0.5 * ref_.alpha_ddot * tau * tau;
    r.alpha_d = ref_.alpha_dot + ref_.alpha_ddot * tau;
    r.alpha_dd = ref_.alpha_ddot;
    r.sigma_d = ref_.sigma_dot + ref_.sigma_ddot * tau;
    r.sigma_dd = ref_.sigma_ddot;
    if (!armed || !was_armed) sigma_int_ = m.sigma;  // the integrated yaw starts at the measured one
    if (ref_.flags & proto::ReferenceFlags::sigma_absolute)
        r.sigma = ref_.sigma + ref_.sigma_dot * tau + 0.5 * ref_.sigma_ddot * tau * tau;
    else
        r.sigma = sigma_int_;
    // thrust cap: the Reference's limit, falling linearly to zero during a ramp
    double cap = ref_.thrust_limit;
    const bool ramping = arming_.state() == proto::ArmState::RAMP_DOWN;
    if (ramping && !was_ramping_) ramp_from_ = out_.achieved[3] < cap ? out_.achieved[3] : cap;
    was_ramping_ = ramping;
    if (ramping) cap = ramp * ramp_from_;
    if (armed) {
        ctl_.step(r, m, cap, dt, true, &out_);
    } else {  // the law is not evaluated while disarmed (CPU budget): zero outputs, fresh memory
        ctl_.reset();
        out_ = ControlOut{};
    }
    if (armed) {
        out_.saturation |= ref_clamped_;
        if (out_.saturation) ++saturated_ticks_;
        sat_window_ |= out_.saturation;
        if (!(ref_.flags & proto::ReferenceFlags::sigma_absolute)) sigma_int_ += r.sigma_d * dt;
        for (int i = 0; i < 4; ++i) pwm_[i] = esc_pulse_us(out_.thrust[i]);
    } else {
        for (uint16_t& p : pwm_) p = 1000;  // zero-throttle pulses while disarmed
    }
    ref_now_ = r;
}

void ControlLoop::fill_status(uint64_t now_us, proto::ControlStatus* s) {
    s->arm_state = arming_.state();
    s->disarm_cause = arming_.cause();
    s->arm_refusal = arming_.refusal();
    s->arm_token = arming_.token();
    s->saturation = sat_window_;
    sat_window_ = 0;
    s->ref_age = have_ref_ ? exact_double(now_us - ref_us_) * 1e-6 : 65.535;
    s->references = references_;
    s->saturated_ticks = uint16_t(saturated_ticks_ > 0xFFFFu ? 0xFFFFu : saturated_ticks_);
    s->yF_dot_ref = ref_now_.yF_d;
    s->sigma_ref = ref_now_.sigma;
    s->alpha_ref = ref_now_.alpha;
    s->FzB = out_.achieved[3];
    s->FyF = out_.achieved[0];
    s->MxF = out_.achieved[1];
    s->MzF = out_.achieved[2];
    s->pwm1 = pwm_[0] * 1e-6;
    s->pwm2 = pwm_[1] * 1e-6;
    s->pwm3 = pwm_[2] * 1e-6;
    s->pwm4 = pwm_[3] * 1e-6;
}

}  // namespace rfv
