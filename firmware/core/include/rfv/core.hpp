// The firmware core: one object holding the whole portable firmware (no hardware access, no clock,
// no heap). The boards (STM32F767, hosted shared library, mps2-an500 emulation) move bytes and
// counter values in and out and call tick() every period; see core_c_api.h for the contract.
//
// Per tick (the 2 ms scheduler, driven by the board's timebase):
//   1. poll(): parse VN-100 bytes (samples time-stamped with now), run the VN-100 configuration,
//      execute host commands (each acknowledged).
//   2. latch both encoders (wrapped 32-bit differences, direction, glitch check) and their edge
//      captures; wheel rates from WheelRateEstimator.
//   3. latch the newest INS sample; fresh only if at most one period old (else ins_stale++).
//   4. Eq. 58 (sigma_dot, alpha_dot with gamma), Eq. 61 (yF_dot), Eq. 62 (sigma_dot_odom),
//      contact flag (ContactDetector).
//   5. queue one Telemetry frame if streaming (or, with link_rf_payload > 0, add the sample to
//      the TelemetryBatch being filled: LinkBatcher); a Status frame every second (and then
//      LinkStatus on the batch link).
// Health: once a second, half a second after each Status (or on READ_HEALTH), on a tick without
// Status or ControlStatus, a Health frame (health.cpp): the board's reset cause, fault record,
// clock source and counters (set_board_health), the VN-100 found (baud, port, model), and per
// wheel whether the counter moved and whether edge times arrive.
// Fault handling: a VN-100 that stops answering shows as ins_fault + ins_state NOT_ANSWERING and
// is reconfigured; encoder glitches are flagged and restart that wheel's rate estimate; a full
// radio TX queue drops whole frames (tx_drops) and the sequence number still advances so the host
// sees the gap; late ticks (> 1.5 periods apart) are counted.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rfv/byte_queue.hpp"
#include "rfv/config.hpp"
#include "rfv/contact.hpp"
#include "rfv/control_loop.hpp"
#include "rfv/core_c_api.h"
#include "rfv/encoder.hpp"
#include "rfv/estimator.hpp"
#include "rfv/link_batcher.hpp"
#include "rfv/vn100_config.hpp"
#include "rfv/vn100_parser.hpp"
#include "rfv/wheel_rate.hpp"
#include "rfv/xbee_rx.hpp"
#include "rfv_frame.hpp"

namespace rfv {

constexpr uint8_t kFwMajor = 0;
constexpr uint8_t kFwMinor = 1;
constexpr uint8_t kFwPatch = 0;

class Core {
public:
    static constexpr size_t kInsRx = 1024, kInsTx = 256, kRadioRx = 512, kRadioTx = 2048;

    explicit Core(const Config& cfg);
    void reset();

    size_t feed_ins(const uint8_t* data, size_t len);
    size_t take_ins_tx(uint8_t* out, size_t max) { return ins_tx_.pop(out, max); }
    size_t feed_radio(const uint8_t* data, size_t len);
    size_t take_radio_tx(uint8_t* out, size_t max) {
        const size_t n = radio_tx_.pop(out, max);
        radio_taken_ += n;
        if (link_.enabled()) link_.on_taken(radio_taken_);
        return n;
    }

    void poll(uint64_t now_us);
    void tick(uint64_t now_us, uint32_t enc1, uint32_t enc2, const rfv_edge_capture* edges);
    void cpu_sample(uint32_t busy_cycles, uint32_t period_cycles);

    void get_state(rfv_state* out) const;
    void get_link_state(rfv_link_state* out) const;
    // Board health (Health message): set by the board layer; see core_c_api.h.
    void set_board_health(const rfv_board_health& h) { board_health_ = h; }
    uint32_t ins_uart_baud() const { return vn_config_.uart_baud(); }
    bool take_fault_clear() {
        const bool c = fault_clear_;
        fault_clear_ = false;
        return c;
    }
    const Config& config() const { return cfg_; }
    const ControlLoop& control() const { return control_; }
    uint32_t control_status_sent() const { return control_status_sent_; }
    void set_control_mode(uint8_t mode) { control_.set_mode(mode); }

private:
    void on_host_bytes(const uint8_t* data, size_t len);
    void handle_frame(const proto::FrameView& f);
    template <class Msg>
    void send(const Msg& m, bool is_telemetry, bool* saturated = nullptr);
    void emit(const uint8_t* frame, size_t len, bool is_telemetry);
    void send_telemetry(uint64_t now_us);
    void send_status(uint64_t now_us);
    void send_config();
    void send_control_status(uint64_t now_us);
    void send_batch_sample(const proto::Telemetry& t);
    void flush_batch();
    void emit_batch(const uint8_t* frame, size_t len, size_t samples);
    void send_link_status();
    void send_health();
    proto::AckResult health_command(const proto::Command& cmd);
    void update_encoder_health(int p, uint32_t raw, const rfv_edge_capture* edge);

    Config cfg_;
    Mat3 mount_{};
    uint32_t hash_ = 0;

    ByteQueue<kInsRx> ins_rx_;
    ByteQueue<kInsTx> ins_tx_;
    ByteQueue<kRadioRx> radio_rx_;
    ByteQueue<kRadioTx> radio_tx_;

    Vn100Parser vn_parser_;
    Vn100Configurator vn_config_;
    proto::FrameParser host_parser_;
    XbeeRx xbee_rx_;
    proto::XbeePacker packer_;
    LinkBatcher link_;
    uint64_t radio_taken_ = 0;  // bytes the board took from radio_tx_ since boot

    EncoderChannel enc_[2];
    WheelRateEstimator rate_[2];
    ContactDetector contact_;
    ControlLoop control_;
    uint64_t poll_us_ = 0;  // now_us of the poll in progress (host frames are handled at it)
    uint32_t control_status_sent_ = 0;

    // newest INS sample
    bool have_ins_ = false;
    bool ins_new_ = false;  // a sample arrived since the last tick
    uint64_t ins_us_ = 0;
    Vn100Sample ins_{};
    Attitude att_{};

    // outputs of the last tick
    double theta_dot_[2] = {0, 0};
    double yF_dot_ = 0, sigma_dot_odom_ = 0;
    uint8_t flags_ = 0;

    bool streaming_ = true;
    bool restarted_ = true;  // next telemetry frame carries streaming_restarted
    uint8_t seq_ = 0;
    uint64_t last_tick_us_ = 0;
    bool have_tick_ = false;
    uint32_t ticks_ = 0, ticks_since_status_ = 0, ticks_per_status_ = 500;

    uint32_t telemetry_sent_ = 0, status_sent_ = 0, acks_sent_ = 0;
    uint32_t ins_stale_ = 0, ins_rx_overflows_ = 0, encoder_glitches_ = 0;
    uint32_t host_rx_errors_ = 0, commands_ = 0, tx_drops_ = 0, saturations_ = 0, late_ticks_ = 0;
    uint32_t radio_rx_overflows_ = 0;

    // Health (health.cpp): the board's part, and per wheel whether it moved and edge times came
    rfv_board_health board_health_{};
    bool fault_clear_ = false;
    uint8_t enc_health_ = 0;  // EncoderHealth bits
    bool health_requested_ = false;  // a Health frame is due (periodic or READ_HEALTH)
    bool control_pending_ = false;   // an arming change or command waits for its ControlStatus
    bool have_enc_ref_[2] = {false, false};
    uint32_t enc_first_[2] = {0, 0};    // counter at the first tick
    rfv_edge_capture enc_edge_[2] = {};  // last edge pair seen
    uint32_t enc_at_edge_[2] = {0, 0};  // counter when that pair last changed

    // CPU load of the current and the last complete status window
    uint64_t cpu_busy_ = 0, cpu_period_ = 0;
    uint16_t cpu_max_e4_ = 0;
    uint16_t cpu_load_e4_last_ = 0, cpu_max_e4_last_ = 0;
};

}  // namespace rfv
