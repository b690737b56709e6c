#include "rfv/core.hpp"

#include <cmath>
#include <cstring>

#include "rfv/exact_double.hpp"

namespace rfv {

// The driver's InsState is sent as the protocol's (Status.ins_state, a plain cast below): the
// values must be the generated enum's, value for value.
static_assert(uint8_t(InsState::Configuring) == uint8_t(proto::InsState::CONFIGURING));
static_assert(uint8_t(InsState::Ok) == uint8_t(proto::InsState::OK));
static_assert(uint8_t(InsState::NotAnswering) == uint8_t(proto::InsState::NOT_ANSWERING));
static_assert(uint8_t(InsState::ConfigRejected) == uint8_t(proto::InsState::CONFIG_REJECTED));
static_assert(uint8_t(InsState::RateExceedsBaud) == uint8_t(proto::InsState::RATE_EXCEEDS_BAUD));

namespace {
constexpr double kTwoPi = 6.28318530717958647692;

proto::XbeeTxOptions xbee_options(const Config& c) {
    proto::XbeeTxOptions o;
    o.dest64 = c.xbee_dest_addr;
    o.escaped = c.xbee_mode == 2;  // API mode 2 (AP=2) escapes 0x7E, 0x7D, 0x11, 0x13
    o.frame_id = c.xbee_tx_status ? 1 : 0;  // non-zero: the XBee answers each request with 0x8B
    o.max_rf_payload = size_t(c.xbee_samples_per_frame) * (proto::Telemetry::kPayloadSize + proto::kFrameOverhead);
    if (o.max_rf_payload < proto::kMaxFixedFrameSize) o.max_rf_payload = proto::kMaxFixedFrameSize;
    if (o.max_rf_payload < c.link_rf_payload) o.max_rf_payload = c.link_rf_payload;
    if (o.max_rf_payload > proto::kXbeeMaxRfPayload) o.max_rf_payload = proto::kXbeeMaxRfPayload;
    return o;
}

uint16_t sat16(uint32_t v) { return v > 0xFFFFu ? 0xFFFFu : uint16_t(v); }
}  // namespace

Core::Core(const Config& cfg) : cfg_(cfg), packer_(xbee_options(cfg)) { reset(); }

void Core::reset() {
    mount_ = from_row_major(cfg_.mount);
    hash_ = config_hash(cfg_);
    ins_rx_.clear();
    ins_tx_.clear();
    radio_rx_.clear();
    radio_tx_.clear();
    vn_parser_.reset();
    vn_config_.configure(cfg_.ins_rate_div, cfg_.ins_reply_timeout_ms, cfg_.ins_max_retries, cfg_.ins_baud);
    host_parser_.reset();
    xbee_rx_.set_escaped(cfg_.xbee_mode == 2);
    packer_ = proto::XbeePacker(xbee_options(cfg_));
    const uint32_t period_ms = cfg_.period_us >= 1000 ? cfg_.period_us / 1000u : 1u;
    link_.configure(cfg_.link_rf_payload, cfg_.link_max_decimation, cfg_.xbee_mode != 0 ? proto::kXbeeTxOverhead : 0,
                    cfg_.link_max_age_ms / period_ms, cfg_.link_probe_ms / period_ms);
    radio_taken_ = 0;
    const uint32_t cpr4 = 4u * cfg_.enc_cpr;
    // Largest step per period that is physically possible: max_wheel_rate over one period.
    const double max_step = double(cfg_.max_wheel_rate) * cfg_.period_us * 1e-6 * cpr4 / kTwoPi;
    const uint32_t max_step_counts = max_step >= 2.0e9 ? 2000000000u : uint32_t(max_step) + 1u;
    enc_[0].configure(cfg_.enc1_dir, cpr4, max_step_counts);
    enc_[1].configure(cfg_.enc2_dir, cpr4, max_step_counts);
    for (auto& r : rate_) r.configure(cfg_.period_us, cfg_.rate_window_max_us);
    contact_.configure(cfg_.contact_threshold, cfg_.contact_hysteresis, cfg_.contact_debounce);
    have_ins_ = false;
    ins_new_ = false;
    ins_us_ = 0;
    ins_ = Vn100Sample{};
    att_ = Attitude{};
    theta_dot_[0] = theta_dot_[1] = 0;
    yF_dot_ = sigma_dot_odom_ = 0;
    flags_ = 0;
    streaming_ = cfg_.stream_at_boot != 0;
    restarted_ = true;
    seq_ = 0;
    last_tick_us_ = 0;
    have_tick_ = false;
    ticks_ = ticks_since_status_ = 0;
    ticks_per_status_ = 1000000u / cfg_.period_us;
    if (ticks_per_status_ == 0) ticks_per_status_ = 1;
    telemetry_sent_ = status_sent_ = acks_sent_ = 0;
    ins_stale_ = ins_rx_overflows_ = encoder_glitches_ = 0;
    host_rx_errors_ = commands_ = tx_drops_ = saturations_ = late_ticks_ = 0;
    radio_rx_overflows_ = 0;
    cpu_busy_ = cpu_period_ = 0;
    cpu_max_e4_ = cpu_load_e4_last_ = cpu_max_e4_last_ = 0;
    control_.reset(hash_);
    poll_us_ = 0;
    control_status_sent_ = 0;
    fault_clear_ = false;
    enc_health_ = 0;
    health_requested_ = false;
    control_pending_ = false;
    have_enc_ref_[0] = have_enc_ref_[1] = false;
}

size_t Core::feed_ins(const uint8_t* data, size_t len) {
    const size_t n = ins_rx_.push(data, len);
    ins_rx_overflows_ += uint32_t(len - n);
    return n;
}

size_t Core::feed_radio(const uint8_t* data, size_t len) {
    const size_t n = radio_rx_.push(data, len);
    radio_rx_overflows_ += uint32_t(len - n);
    return n;
}

void Core::poll(uint64_t now_us) {
    // The receive queues are read in place, a run of bytes at a time (peek/consume), and the
    // parsers store a packet's bytes up to the next one they decide on (push_some): the same
    // events in the same order as byte by byte, without a parser call per byte.
    const uint8_t* data;
    size_t avail;
    while ((avail = ins_rx_.peek(&data)) > 0) {
        for (size_t used = 0; used < avail;) {
            used += vn_parser_.push_some(data + used, avail - used);
            for (;;) {
                const Vn100Parser::Event ev = vn_parser_.next();
                if (ev == Vn100Parser::Event::None) break;
                if (ev == Vn100Parser::Event::Sample) {
                    const Vn100Sample& s = vn_parser_.sample();
                    bool finite = true;
                    for (int i = 0; i < 3; ++i)
                        finite = finite && std::isfinite(s.ypr_deg[i]) && std::isfinite(s.rate[i]);
                    if (!finite) continue;  // a CRC-valid packet with NaN is not a usable sample
                    ins_ = s;
                    have_ins_ = true;
                    ins_new_ = true;  // attitude computed once, at the tick that latches it
                    ins_us_ = now_us;
                    vn_config_.on_sample(now_us);
                } else {
                    vn_config_.on_line(vn_parser_.line(), vn_parser_.line_len(), now_us);
                }
            }
        }
        ins_rx_.consume(avail);
    }
    char cmd[48];
    const size_t n = vn_config_.poll(now_us, cmd, sizeof cmd);
    if (n > 0) ins_tx_.push_all(reinterpret_cast<const uint8_t*>(cmd), n);

    poll_us_ = now_us;
    while ((avail = radio_rx_.peek(&data)) > 0) {
        if (cfg_.xbee_mode != 0) {
            for (size_t used = 0; used < avail;) {
                size_t k = 0;
                const bool got = xbee_rx_.push_some(data + used, avail - used, &k);
                used += k;
                if (got) {
                    do {
                        on_host_bytes(xbee_rx_.data(), xbee_rx_.len());
                    } while (xbee_rx_.next());
                }
            }
        } else {
            on_host_bytes(data, avail);
        }
        radio_rx_.consume(avail);
    }
}

void Core::on_host_bytes(const uint8_t* data, size_t len) {
    const uint32_t crc_before = host_parser_.crc_failures();
    for (size_t used = 0; used < len;) {
        size_t k = 0;
        if (host_parser_.push_some(data + used, len - used, &k)) {
            do {
                handle_frame(host_parser_.frame());
            } while (host_parser_.next());
        }
        used += k;
    }
    host_rx_errors_ += host_parser_.crc_failures() - crc_before;
}

void Core::handle_frame(const proto::FrameView& f) {
    if (f.msg_id == proto::Reference::kId) {
        proto::Reference ref;
        if (proto::decode(f.payload, f.len, &ref)) control_.on_reference(ref, poll_us_);
        else ++host_rx_errors_;
        return;
    }
    proto::Command cmd;
    if (f.msg_id != proto::Command::kId || !proto::decode(f.payload, f.len, &cmd)) {
        ++host_rx_errors_;  // a board-to-host message sent to the board
        return;
    }
    ++commands_;
    control_.host_frame(poll_us_);
    proto::Ack ack;
    ack.code = cmd.code;
    ack.cmd_seq = f.seq;
    ack.result = proto::AckResult::OK;
    bool send_cfg = false, send_ctl = false;
    switch (cmd.code) {
        case proto::CommandCode::START_STREAM:
        case proto::CommandCode::STOP_STREAM:
        case proto::CommandCode::ZERO_ENCODERS:
        case proto::CommandCode::READ_CONFIG:
            if (cmd.arg != 0) {
                ack.result = proto::AckResult::BAD_ARGUMENT;
                break;
            }
            if (cmd.code == proto::CommandCode::START_STREAM) {
                // no streaming_restarted here: the flag marks a boot (seq and t_board restart),
                // which hosts treat as a new segment; seq and the board clock just go on
                streaming_ = true;
            } else if (cmd.code == proto::CommandCode::STOP_STREAM) {
                if (streaming_) flush_batch();  // the samples of the last partial batch go out
                streaming_ = false;
            } else if (cmd.code == proto::CommandCode::ZERO_ENCODERS) {
                enc_[0].zero();
                enc_[1].zero();
                rate_[0].rebase(enc_[0].counts());
                rate_[1].rebase(enc_[1].counts());
            } else {
                send_cfg = true;
            }
            break;
        case proto::CommandCode::ARM:
        case proto::CommandCode::DISARM:
        case proto::CommandCode::KILL: {
            // arming conditions as the last tick saw them
            const bool contact = (flags_ & proto::TelemetryFlags::wheel_contact) != 0;
            const bool ins_ok = (flags_ & proto::TelemetryFlags::ins_fresh) && !(flags_ & proto::TelemetryFlags::ins_fault);
            ack.result = control_.command(cmd.code, cmd.arg, contact, ins_ok, poll_us_);
            send_ctl = true;
            break;
        }
        case proto::CommandCode::SAVE_INS_CONFIG:
        case proto::CommandCode::INS_RECONFIGURE:
        case proto::CommandCode::CLEAR_FAULT_RECORD:
        case proto::CommandCode::READ_HEALTH:
            ack.result = health_command(cmd);
            break;
        default:
            ack.result = proto::AckResult::UNKNOWN_COMMAND;
            break;
    }
    send(ack, false);
    ++acks_sent_;
    if (send_cfg) send_config();
    if (send_ctl) {
        control_.take_changed();
        send_control_status(poll_us_);
    }
}

void Core::emit(const uint8_t* frame, size_t len, bool is_telemetry) {
    if (cfg_.xbee_mode == 0) {
        if (!radio_tx_.push_all(frame, len)) ++tx_drops_;
        return;
    }
    uint8_t req[proto::xbee_tx_max_size(proto::kXbeeMaxRfPayload, true)];
    auto flush = [&]() {
        const size_t pending = packer_.pending_frames();
        if (pending == 0) return;
        const size_t n = packer_.flush(req, sizeof req);
        if (n == 0 || !radio_tx_.push_all(req, n)) tx_drops_ += uint32_t(pending);
    };
    if (!packer_.add(frame, len)) {
        flush();
        if (!packer_.add(frame, len)) {
            ++tx_drops_;
            return;
        }
    }
    if (!is_telemetry || packer_.pending_frames() >= cfg_.xbee_samples_per_frame) flush();
}

template <class Msg>
void Core::send(const Msg& m, bool is_telemetry, bool* saturated) {
    uint8_t frame[proto::kMaxFrameSize];
    const size_t n = proto::write_message(m, seq_, frame, sizeof frame, saturated);
    ++seq_;  // advances even if the frame is dropped, so the host counts the loss
    if (n > 0) emit(frame, n, is_telemetry);
}
template void Core::send<proto::Health>(const proto::Health&, bool, bool*);  // health.cpp

void Core::tick(uint64_t now_us, uint32_t enc1, uint32_t enc2, const rfv_edge_capture* edges) {
    poll(now_us);
    ++ticks_;
    if (have_tick_ && now_us - last_tick_us_ > uint64_t(cfg_.period_us) * 3 / 2) ++late_ticks_;
    have_tick_ = true;
    last_tick_us_ = now_us;

    // 2. encoders and wheel rates
    const uint32_t raw[2] = {enc1, enc2};
    bool glitch = false;
    for (int p = 0; p < 2; ++p) {
        enc_[p].update(raw[p]);
        update_encoder_health(p, raw[p], edges ? &edges[p] : nullptr);
        if (enc_[p].glitch()) {
            glitch = true;
            ++encoder_glitches_;
            rate_[p].reset();
        }
        const double counts_per_s =
            rate_[p].update(now_us, enc_[p].counts(), raw[p], edges ? &edges[p] : nullptr);
        theta_dot_[p] = enc_[p].rate_from_counts(counts_per_s);
    }

    // 3. latch the newest INS sample (Eq. 58 and the attitude contract, once per tick at most);
    //    fresh only if it is at most one period old
    if (ins_new_) {
        ins_new_ = false;
        att_ = attitude_from_vn100(mount_, ins_.ypr_deg[0], ins_.ypr_deg[1], ins_.ypr_deg[2], ins_.rate);
    }
    const bool fresh = have_ins_ && now_us - ins_us_ <= cfg_.period_us;
    if (!fresh) ++ins_stale_;

    // 4. Eqs. 61, 62 and the contact flag
    const double R = cfg_.wheel_radius, L = cfg_.half_track;
    yF_dot_ = forward_speed(R, att_.w.v[0], theta_dot_[0], theta_dot_[1]);
    sigma_dot_odom_ = yaw_rate_odometry(R, L, att_.e.gamma, theta_dot_[0], theta_dot_[1]);
    if (fresh) contact_.update(std::fabs(att_.rates.sigma_dot - sigma_dot_odom_));

    const InsState st = vn_config_.state();
    uint8_t flags = 0;
    if (fresh) flags |= proto::TelemetryFlags::ins_fresh;
    if (contact_.contact()) flags |= proto::TelemetryFlags::wheel_contact;
    if (st == InsState::NotAnswering || st == InsState::ConfigRejected || st == InsState::RateExceedsBaud)
        flags |= proto::TelemetryFlags::ins_fault;
    if (glitch) flags |= proto::TelemetryFlags::encoder_glitch;

    // closed loop (control_loop.hpp): arming rules, controller, allocation, ESC pulses
    const ControlMeas meas{att_.e.sigma, att_.e.alpha, yF_dot_, att_.rates.sigma_dot, att_.rates.alpha_dot};
    control_.stir(uint32_t(ins_.time_startup_ns));
    control_.tick(now_us, cfg_.period_us * 1e-6, meas, contact_.contact(), fresh,
                  (flags & proto::TelemetryFlags::ins_fault) != 0);
    const bool control_changed = control_.take_changed();

    // 5. frames
    if (streaming_) {
        if (restarted_) flags |= proto::TelemetryFlags::streaming_restarted;
        restarted_ = false;
        flags_ = flags;
        send_telemetry(now_us);
    } else {
        flags_ = flags;
    }
    // At most one of Status, ControlStatus and Health per tick (each frame's cost on its own
    // tick, so the worst cycle carries one): Status first, then ControlStatus, then Health,
    // which waits for the next tick without either (it is due half a second after Status, or
    // asked for by READ_HEALTH). An arming change on a Status tick (a failsafe starting its
    // ramp or disarming) is reported in the next tick: it is never dropped, since no periodic
    // ControlStatus follows once disarmed.
    const bool status_due = ++ticks_since_status_ >= ticks_per_status_;
    if (ticks_since_status_ == ticks_per_status_ / 2) health_requested_ = true;
    if (control_changed) control_pending_ = true;
    if (status_due) {
        ticks_since_status_ = 0;
        send_status(now_us);
    } else if (control_pending_ || (ticks_since_status_ == 1 && control_.arming().armed())) {
        // ControlStatus: on every arming change and command, and while armed in the tick after
        // each Status (not in the same tick, which already carries the Status frame's cost)
        control_pending_ = false;
        send_control_status(now_us);
    } else if (health_requested_) {
        health_requested_ = false;
        send_health();
    }
}

void Core::send_control_status(uint64_t now_us) {
    proto::ControlStatus s;
    control_.fill_status(now_us, &s);
    send(s, false);
    ++control_status_sent_;
}

void Core::send_telemetry(uint64_t now_us) {
    proto::Telemetry t;
    t.t_board = exact_double(now_us) * 1e-6;
    t.flags = flags_;
    t.gamma = att_.e.gamma;
    t.sigma = att_.e.sigma;
    t.alpha = att_.e.alpha;
    t.theta1 = enc_[0].angle();
    t.theta2 = enc_[1].angle();
    t.wx = att_.w.v[0];
    t.wy = att_.w.v[1];
    t.wz = att_.w.v[2];
    t.sigma_dot = att_.rates.sigma_dot;
    t.alpha_dot = att_.rates.alpha_dot;
    t.yF_dot = yF_dot_;
    t.sigma_dot_odom = sigma_dot_odom_;
    if (link_.enabled()) {
        send_batch_sample(t);
        return;
    }
    bool sat = false;
    send(t, true, &sat);
    if (sat) {
        ++saturations_;
        flags_ |= proto::TelemetryFlags::saturated;
    }
    ++telemetry_sent_;
}

void Core::send_status(uint64_t now_us) {
    // close the CPU-load window
    cpu_load_e4_last_ = cpu_period_ ? sat16(uint32_t(cpu_busy_ * 10000u / cpu_period_)) : 0;
    cpu_max_e4_last_ = cpu_max_e4_;
    cpu_busy_ = cpu_period_ = 0;
    cpu_max_e4_ = 0;

    proto::Status s;
    s.uptime = exact_double(now_us) * 1e-6;
    s.fw_major = kFwMajor;
    s.fw_minor = kFwMinor;
    s.fw_patch = kFwPatch;
    s.protocol_version = proto::kProtocolVersion;
    s.config_hash = hash_;
    s.ins_state = static_cast<proto::InsState>(vn_config_.state());
    s.streaming = streaming_ ? 1 : 0;
    s.cpu_load = cpu_load_e4_last_ * 1e-4;
    s.cpu_load_max = cpu_max_e4_last_ * 1e-4;
    s.ins_crc_errors = sat16(vn_parser_.crc_errors());
    s.ins_stale = sat16(ins_stale_);
    s.encoder_glitches = sat16(encoder_glitches_);
    s.host_rx_errors = sat16(host_rx_errors_);
    s.tx_drops = sat16(tx_drops_);
    s.saturations = sat16(saturations_);
    s.ins_config_retries = sat16(vn_config_.retries());
    send(s, false);
    ++status_sent_;
    if (link_.enabled()) send_link_status();
}

void Core::send_batch_sample(const proto::Telemetry& t) {
    if (link_.update_decimation(radio_tx_.size())) flush_batch();  // a batch has one k
    const uint32_t index = ticks_ - 1;  // telemetry periods since boot
    if (!link_.take(index)) return;     // not sent: declared by the batches' decimation
    if (link_.due(index)) flush_batch();
    uint8_t frame[LinkBatcher::kMaxFrame];
    size_t samples = 0;
    bool sat = false;
    const size_t n = link_.add(t, index, seq_, frame, sizeof frame, &samples, &sat);
    if (n > 0) {
        ++seq_;
        emit_batch(frame, n, samples);
    }
    if (sat) {
        ++saturations_;
        flags_ |= proto::TelemetryFlags::saturated;
    }
    ++telemetry_sent_;
}

void Core::flush_batch() {
    if (!link_.enabled()) return;
    uint8_t frame[LinkBatcher::kMaxFrame];
    size_t samples = 0;
    const size_t n = link_.flush(seq_, frame, sizeof frame, &samples);
    if (n == 0) return;
    ++seq_;
    emit_batch(frame, n, samples);
}

void Core::emit_batch(const uint8_t* frame, size_t len, size_t samples) {
    // One batch frame per RF packet: in API mode its own 0x10 request.
    bool ok;
    if (cfg_.xbee_mode == 0) {
        ok = radio_tx_.push_all(frame, len);
    } else {
        uint8_t req[proto::xbee_tx_max_size(proto::kXbeeMaxRfPayload, true)];
        ok = packer_.add(frame, len);
        const size_t n = ok ? packer_.flush(req, sizeof req) : 0;
        ok = n > 0 && radio_tx_.push_all(req, n);
    }
    if (ok) {
        link_.on_queued(samples, cfg_.xbee_mode == 0 ? len : len + proto::kXbeeTxOverhead,
                        radio_taken_ + radio_tx_.size());
    } else {
        ++tx_drops_;
        link_.on_dropped(samples);
    }
}

void Core::send_link_status() {
    rfv_link_state l;
    get_link_state(&l);
    proto::LinkStatus m;
    m.samples_taken = l.samples_taken;
    m.samples_not_sent = l.samples_not_sent;
    m.samples_queued = l.samples_queued;
    m.samples_dropped = l.samples_dropped;
    m.samples_sent = l.samples_sent;
    m.tx_status_ok = sat16(l.tx_status_ok);
    m.tx_status_failed = sat16(l.tx_status_failed);
    m.decimation = l.decimation;
    m.batch_pending = l.batch_pending;
    m.queue_bytes = l.queue_bytes;
    m.rf_payload = cfg_.link_rf_payload;
    send(m, false);
}

void Core::get_link_state(rfv_link_state* o) const {
    std::memset(o, 0, sizeof *o);
    o->samples_taken = link_.taken();
    o->samples_not_sent = link_.not_sent();
    o->samples_queued = link_.queued();
    o->samples_dropped = link_.dropped();
    o->samples_sent = link_.sent();
    o->tx_status_ok = xbee_rx_.tx_status_ok();
    o->tx_status_failed = xbee_rx_.tx_status_failed();
    o->queue_bytes = uint16_t(radio_tx_.size());
    o->decimation = link_.decimation();
    o->batch_pending = uint8_t(link_.pending());
}

void Core::send_config() {
    proto::Config c;
    c.config_hash = hash_;
    c.enc_cpr = cfg_.enc_cpr;
    c.enc1_dir = cfg_.enc1_dir;
    c.enc2_dir = cfg_.enc2_dir;
    c.wheel_radius = cfg_.wheel_radius;
    c.half_track = cfg_.half_track;
    double* m[9] = {&c.m00, &c.m01, &c.m02, &c.m10, &c.m11, &c.m12, &c.m20, &c.m21, &c.m22};
    for (int i = 0; i < 9; ++i) *m[i] = cfg_.mount[i];
    c.ins_baud = cfg_.ins_baud;
    c.radio_baud = cfg_.radio_baud;
    c.xbee_mode = static_cast<proto::XbeeMode>(cfg_.xbee_mode);
    c.ins_rate_div = cfg_.ins_rate_div;
    c.period = cfg_.period_us * 1e-6;
    c.contact_threshold = cfg_.contact_threshold;
    send(c, false);
}

void Core::cpu_sample(uint32_t busy_cycles, uint32_t period_cycles) {
    if (period_cycles == 0) return;
    cpu_busy_ += busy_cycles;
    cpu_period_ += period_cycles;
    const uint16_t e4 = sat16(uint32_t(uint64_t(busy_cycles) * 10000u / period_cycles));
    if (e4 > cpu_max_e4_) cpu_max_e4_ = e4;
}

void Core::get_state(rfv_state* o) const {
    std::memset(o, 0, sizeof *o);
    o->last_tick_us = last_tick_us_;
    o->last_ins_us = ins_us_;
    o->sigma = att_.e.sigma;
    o->gamma = att_.e.gamma;
    o->alpha = att_.e.alpha;
    o->wx = att_.w.v[0];
    o->wy = att_.w.v[1];
    o->wz = att_.w.v[2];
    o->sigma_dot = att_.rates.sigma_dot;
    o->alpha_dot = att_.rates.alpha_dot;
    o->gamma_dot = att_.rates.gamma_dot;
    o->theta1 = enc_[0].angle();
    o->theta2 = enc_[1].angle();
    o->theta1_dot = theta_dot_[0];
    o->theta2_dot = theta_dot_[1];
    o->yF_dot = yF_dot_;
    o->sigma_dot_odom = sigma_dot_odom_;
    o->ins_time_startup = double(ins_.time_startup_ns) * 1e-9;
    o->ticks = ticks_;
    o->telemetry_sent = telemetry_sent_;
    o->status_sent = status_sent_;
    o->acks_sent = acks_sent_;
    o->ins_packets = vn_parser_.packets();
    o->ins_crc_errors = vn_parser_.crc_errors();
    o->ins_stale = ins_stale_;
    o->ins_config_retries = vn_config_.retries();
    o->ins_rx_overflows = ins_rx_overflows_;
    o->encoder_glitches = encoder_glitches_;
    o->host_rx_errors = host_rx_errors_;
    o->commands = commands_;
    o->tx_drops = tx_drops_;
    o->saturations = saturations_;
    o->late_ticks = late_ticks_;
    o->config_hash = hash_;
    o->cpu_load_e4 = cpu_load_e4_last_;
    o->cpu_load_max_e4 = cpu_max_e4_last_;
    o->ins_state = static_cast<uint8_t>(vn_config_.state());
    o->streaming = streaming_ ? 1 : 0;
    o->flags = flags_;
    o->ins_config_step = static_cast<uint8_t>(vn_config_.step());
}

}  // namespace rfv
