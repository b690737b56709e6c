// The simulated board XBee (air_module.h): serial buffer with CTS, packetiser, radio channel,
// transmit statuses; and rfv_board_periods_air, the core's periods with this module in the loop.
// Hosted build only (std::vector; the MCU build has neither this file nor a heap).
#include "air_module.h"
#include "period_rules.hpp"

#include <cstring>
#include <new>
#include <vector>

namespace {

struct Ready {
    double t;       // board time it was cut [s]
    uint32_t used;  // serial bytes it holds in the buffer
    uint16_t len;
    uint8_t fid;
    uint8_t options;
    uint8_t rf[RFV_AIR_MAX_RF];
};

}  // namespace

// layouts bound by host/rfv/firmware/air_module.py
static_assert(sizeof(void*) != 8 || sizeof(rfv_air_config) == 104, "rfv_air_config layout: air_module.py AirConfig");
static_assert(sizeof(rfv_air_packet) == 152, "rfv_air_packet layout: air_module.py PACKET_DTYPE");
static_assert(sizeof(rfv_air_state) == 120, "rfv_air_state layout: air_module.py AirState");
static_assert(sizeof(void*) != 8 || sizeof(rfv_board_air_run) == 64, "rfv_board_air_run layout: air_module.py BoardAirRun");

struct rfv_air {
    rfv_air_config cfg;
    std::vector<double> air_time;
    std::vector<uint32_t> air_bytes;
    std::vector<uint8_t> status_frames;
    std::vector<uint8_t> status_lens;
    std::vector<double> loss;
    std::vector<uint8_t> buf;       // serial receive buffer, not yet cut into packets
    std::vector<Ready> ready;       // cut, waiting for the channel (oldest first)
    std::vector<rfv_air_packet> flight;  // on the air (oldest first)
    std::vector<uint8_t> statuses;  // 0x8B frames for the board's UART
    std::vector<uint8_t> draws;     // backoff draws not yet taken
    size_t draw_at = 0;
    std::vector<uint8_t> frame;     // scratch: one unescaped API frame
    bool cts = true;
    double free_at = 0.0;
    double busy_s = 0.0;
    uint32_t ready_bytes = 0;
    rfv_air_state counters{};
};

namespace {

uint32_t fill(const rfv_air* m) { return static_cast<uint32_t>(m->buf.size()) + m->ready_bytes; }

void add_status(rfv_air* m, uint8_t fid, int kind) {
    if (!fid) return;
    const size_t at = static_cast<size_t>(kind) * 256 + fid;
    const uint8_t* f = m->status_frames.data() + at * m->cfg.status_stride;
    m->statuses.insert(m->statuses.end(), f, f + m->status_lens[at]);
}

bool lost_at(const rfv_air* m, double t) {
    for (size_t i = 0; i < m->cfg.n_loss_windows; ++i)
        if (m->loss[2 * i] <= t && t < m->loss[2 * i + 1]) return true;
    return false;
}

// The first API frame at the start of buf (which starts with the start byte): 0 = not complete
// yet; else the raw bytes it spans, with ok = its checksum holds (m->frame holds its data).
size_t split_api_frame(rfv_air* m, bool* ok) {
    const std::vector<uint8_t>& buf = m->buf;
    const size_t n = buf.size();
    const rfv_air_config& c = m->cfg;
    std::vector<uint8_t>& out = m->frame;
    *ok = false;
    if (n < 4) return 0;
    if (!c.escaped) {
        const size_t length = (static_cast<size_t>(buf[1]) << 8) | buf[2];
        if (length == 0 || length > c.max_frame_data) return 1;
        if (n < length + 4) return 0;
        out.assign(buf.begin() + 3, buf.begin() + 3 + static_cast<long>(length));
        unsigned sum = buf[3 + length];
        for (uint8_t b : out) sum += b;
        *ok = (sum & 0xFF) == 0xFF;
        return length + 4;
    }
    out.clear();
    size_t j = 1, target = 0;
    while (target == 0 || out.size() < target) {
        if (j >= n) return 0;
        uint8_t b = buf[j];
        if (b == c.start_byte) return j;  // a new frame starts inside this one: it was broken
        if (b == c.escape_byte) {
            if (j + 1 >= n) return 0;
            b = static_cast<uint8_t>(buf[j + 1] ^ 0x20);
            j += 2;
        } else {
            j += 1;
        }
        out.push_back(b);
        if (target == 0 && out.size() == 2) {
            const size_t length = (static_cast<size_t>(out[0]) << 8) | out[1];
            if (length == 0 || length > c.max_frame_data) return 1;
            target = length + 3;
        }
    }
    unsigned sum = 0;
    for (size_t i = 2; i < out.size(); ++i) sum += out[i];  // data and checksum
    *ok = (sum & 0xFF) == 0xFF;
    out.erase(out.begin(), out.begin() + 2);
    out.pop_back();
    return j;
}

void push_ready(rfv_air* m, double t, const uint8_t* rf, size_t len, uint8_t fid, uint8_t options, uint32_t used) {
    Ready r;
    r.t = t;
    r.used = used;
    r.len = static_cast<uint16_t>(len);
    r.fid = fid;
    r.options = options;
    std::memcpy(r.rf, rf, len);
    m->ready.push_back(r);
    m->ready_bytes += used;
}

void packetise(rfv_air* m, double t, bool idle) {
    std::vector<uint8_t>& buf = m->buf;
    const rfv_air_config& c = m->cfg;
    const size_t np_max = c.max_rf_payload;
    if (!c.api) {
        while (buf.size() >= np_max || (idle && !buf.empty())) {
            const size_t k = buf.size() < np_max ? buf.size() : np_max;
            push_ready(m, t, buf.data(), k, 0, 0, static_cast<uint32_t>(k));
            buf.erase(buf.begin(), buf.begin() + static_cast<long>(k));
        }
        return;
    }
    while (!buf.empty()) {
        size_t i = 0;
        while (i < buf.size() && buf[i] != c.start_byte) ++i;
        if (i == buf.size()) {
            buf.clear();
            return;
        }
        if (i) buf.erase(buf.begin(), buf.begin() + static_cast<long>(i));
        bool ok = false;
        const size_t used = split_api_frame(m, &ok);
        if (used == 0) return;
        buf.erase(buf.begin(), buf.begin() + static_cast<long>(used));
        if (!ok) {
            m->counters.frames_broken += 1;
            continue;
        }
        const std::vector<uint8_t>& data = m->frame;
        if (data[0] != c.tx_request || data.size() < c.tx_rf_offset) continue;  // AT commands etc.
        const size_t rf_len = data.size() - c.tx_rf_offset;
        const uint8_t fid = data[1];
        if (rf_len > np_max) {
            m->counters.too_large += 1;
            add_status(m, fid, RFV_AIR_STATUS_TOO_LARGE);
            continue;
        }
        push_ready(m, t, data.data() + c.tx_rf_offset, rf_len, fid, data[c.tx_options_offset],
                   static_cast<uint32_t>(used));
    }
}

uint32_t take_draw(rfv_air* m) {
    if (m->draw_at >= m->draws.size()) {
        m->counters.draw_missing = 1;  // the caller fed too few draws: reported in the state
        return 0;
    }
    return m->draws[m->draw_at++];
}

}  // namespace

extern "C" {

rfv_air* rfv_air_create(const rfv_air_config* cfg) {
    if (!cfg || cfg->max_rf_payload > RFV_AIR_MAX_RF || cfg->n_units == 0 || cfg->n_units > RFV_AIR_MAX_UNITS ||
        !cfg->air_time || !cfg->air_bytes || !cfg->status_frames || !cfg->status_lens ||
        cfg->cts_margin >= cfg->serial_buffer || (cfg->n_loss_windows && !cfg->loss_windows))
        return nullptr;
    rfv_air* m = new (std::nothrow) rfv_air();
    if (!m) return nullptr;
    m->cfg = *cfg;
    const size_t lens = cfg->max_rf_payload + 1;
    m->air_time.assign(cfg->air_time, cfg->air_time + 2 * cfg->n_units * lens);
    m->air_bytes.assign(cfg->air_bytes, cfg->air_bytes + 2 * lens);
    m->status_frames.assign(cfg->status_frames, cfg->status_frames + RFV_AIR_STATUS_KINDS * 256 * cfg->status_stride);
    m->status_lens.assign(cfg->status_lens, cfg->status_lens + RFV_AIR_STATUS_KINDS * 256);
    m->loss.assign(cfg->loss_windows, cfg->loss_windows + 2 * cfg->n_loss_windows);
    m->cfg.air_time = nullptr;  // the copies above are used
    m->cfg.air_bytes = nullptr;
    m->cfg.status_frames = m->cfg.status_lens = nullptr;
    m->cfg.loss_windows = nullptr;
    m->buf.reserve(cfg->serial_buffer);
    return m;
}

void rfv_air_destroy(rfv_air* m) { delete m; }

void rfv_air_feed_draws(rfv_air* m, const uint8_t* units, size_t n) {
    if (!m || !units) return;
    if (m->draw_at) {
        m->draws.erase(m->draws.begin(), m->draws.begin() + static_cast<long>(m->draw_at));
        m->draw_at = 0;
    }
    m->draws.insert(m->draws.end(), units, units + n);
}

int64_t rfv_air_room(rfv_air* m) {
    if (!m) return 0;
    const int64_t threshold = static_cast<int64_t>(m->cfg.serial_buffer) - m->cfg.cts_margin;
    const int64_t f = fill(m);
    if (m->cts && f >= threshold) {
        m->cts = false;
    } else if (!m->cts && static_cast<int64_t>(m->cfg.serial_buffer) - f >= m->cfg.cts_reassert_free) {
        m->cts = true;
    }
    if (!m->cts) return 0;
    return threshold - f > 0 ? threshold - f : 0;
}

void rfv_air_accept(rfv_air* m, const uint8_t* data, size_t len, double t) {
    if (!m) return;
    m->counters.bytes_in += len;
    const int64_t space_signed = static_cast<int64_t>(m->cfg.serial_buffer) - fill(m);
    const size_t space = space_signed > 0 ? static_cast<size_t>(space_signed) : 0;
    if (len > space) {
        m->counters.bytes_dropped += len - space;
        len = space;
    }
    if (len) m->buf.insert(m->buf.end(), data, data + len);
    packetise(m, t, static_cast<double>(len) < m->cfg.uart_bytes_per_period - 1.0);
}

void rfv_air_packetise(rfv_air* m, double t, int idle) {
    if (m) packetise(m, t, idle != 0);
}

size_t rfv_air_advance(rfv_air* m, double t, rfv_air_packet* out, size_t max) {
    if (!m) return 0;
    const rfv_air_config& c = m->cfg;
    const size_t lens = c.max_rf_payload + 1;
    size_t used = 0;
    while (used < m->ready.size() && m->free_at <= t) {
        const Ready& r = m->ready[used++];
        m->ready_bytes -= r.used;  // the packet leaves the serial buffer for the radio
        const bool ack = c.acks && !(r.options & c.tx_option_disable_ack);
        const uint32_t units = c.n_units > 1 ? take_draw(m) : 0;
        const double start = r.t > m->free_at ? r.t : m->free_at;
        double dur = m->air_time[(static_cast<size_t>(ack) * c.n_units + units) * lens + r.len];
        int kind = RFV_AIR_STATUS_OK;
        if (ack && lost_at(m, start)) {
            dur += static_cast<double>(c.mac_retries) * dur;  // the retries before it gives up
            kind = RFV_AIR_STATUS_FAILED;
            m->counters.status_failed += 1;
        }
        m->free_at = start + dur;
        m->busy_s += dur;
        m->counters.packets += 1;
        m->counters.rf_bytes += r.len;
        const uint32_t ab = m->air_bytes[static_cast<size_t>(ack) * lens + r.len];
        m->counters.air_bytes += ab;
        rfv_air_packet p;
        p.start = start;
        p.end = start + dur;
        p.air_bytes = ab;
        p.len = r.len;
        p.frame_id = r.fid;
        p.status = c.status_codes[kind];
        std::memcpy(p.rf, r.rf, r.len);
        m->flight.push_back(p);
    }
    if (used) m->ready.erase(m->ready.begin(), m->ready.begin() + static_cast<long>(used));
    size_t done = 0;
    while (done < m->flight.size() && done < max && m->flight[done].end <= t) {
        const rfv_air_packet& p = m->flight[done];
        add_status(m, p.frame_id, p.status == c.status_codes[RFV_AIR_STATUS_OK] ? RFV_AIR_STATUS_OK
                                                                                  : RFV_AIR_STATUS_FAILED);
        if (out) out[done] = p;
        ++done;
    }
    if (done) m->flight.erase(m->flight.begin(), m->flight.begin() + static_cast<long>(done));
    return done;
}

size_t rfv_air_take_statuses(rfv_air* m, uint8_t* out, size_t max) {
    if (!m || !out) return 0;
    const size_t n = m->statuses.size() < max ? m->statuses.size() : max;
    std::memcpy(out, m->statuses.data(), n);
    m->statuses.erase(m->statuses.begin(), m->statuses.begin() + static_cast<long>(n));
    return n;
}

void rfv_air_get_state(const rfv_air* m, rfv_air_state* out) {
    if (!m || !out) return;
    *out = m->counters;
    out->free_at = m->free_at;
    out->busy_s = m->busy_s;
    out->next_end = m->flight.empty() ? -1.0 : m->flight.front().end;
    out->buf_n = static_cast<uint32_t>(m->buf.size());
    out->ready_bytes = m->ready_bytes;
    out->ready_n = static_cast<uint32_t>(m->ready.size());
    out->flight_n = static_cast<uint32_t>(m->flight.size());
    out->status_n = static_cast<uint32_t>(m->statuses.size());
    out->draws = static_cast<uint32_t>(m->draws.size() - m->draw_at);
    out->cts = m->cts ? 1 : 0;
}

size_t rfv_board_periods_air(rfv_core* core, rfv_air* air, rfv_board_period_io* io, size_t n,
                             rfv_board_air_run* run) {
    // air_module.h: SimBoard.step()'s radio side around rfv_board_period, period by period
    if (!io || !run || !air || !run->t_end) return 0;
    run->stop = RFV_RUN_STOP_NONE;
    run->fault_clear = 0;
    std::vector<uint8_t> status_in;
    for (size_t k = 0; k < n; ++k) {
        const double credit = run->radio_credit + run->radio_bytes_per_period;
        int64_t take = static_cast<int64_t>(credit);  // credit >= 0: truncation = floor
        bool held = false;
        if (run->honour_cts) {
            const int64_t room = rfv_air_room(air);  // idempotent for an unchanged buffer
            if (room < take) {
                take = room;
                held = true;
            }
        }
        const size_t bound = air->ready.size() + air->flight.size() + air->buf.size() + static_cast<size_t>(take) + 1;
        if ((air->cfg.n_units > 1 && air->draws.size() - air->draw_at < bound) ||
            run->packets_max - run->n_packets < bound) {
            run->stop = RFV_RUN_STOP_DRAWS;
            return k;
        }
        if (held) run->cts_waits += 1;
        if (!air->statuses.empty()) {  // step(): the radio's statuses reach the core before the tick
            status_in.swap(air->statuses);
            air->statuses.clear();
            io[k].radio_in = status_in.data();
            io[k].radio_len = status_in.size();
        }
        io[k].radio_max = static_cast<size_t>(take);
        const size_t got = rfv_board_period(core, &io[k]);
        io[k].radio_in = nullptr;
        io[k].radio_len = 0;
        status_in.clear();
        run->radio_credit = rfv_hosted::credit_after(credit, got, take);
        rfv_air_accept(air, io[k].radio_out, got, run->t_end[k]);
        run->n_packets += rfv_air_advance(air, run->t_end[k], run->packets + run->n_packets,
                                          run->packets_max - run->n_packets);
        if (rfv_hosted::sensor_stop(core, io[k], run)) return k + 1;
    }
    return n;
}

}  // extern "C"
