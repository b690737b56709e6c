#include "rfv/vn100_config.hpp"

#include <cstring>

#include "rfv/vn100_parser.hpp"

namespace rfv {

namespace {
// Appends src to out[pos..cap) and returns the new position (truncates at cap - 1).
size_t append(char* out, size_t cap, size_t pos, const char* src) {
    while (*src && pos + 1 < cap) out[pos++] = *src++;
    out[pos] = '\0';
    return pos;
}

size_t append_uint(char* out, size_t cap, size_t pos, unsigned v) {
    char tmp[12];
    int n = 0;
    do {
        tmp[n++] = char('0' + v % 10);
        v /= 10;
    } while (v && n < 11);
    while (n > 0 && pos + 1 < cap) out[pos++] = tmp[--n];
    out[pos] = '\0';
    return pos;
}

bool starts_with(const char* body, size_t len, const char* prefix) {
    const size_t n = std::strlen(prefix);
    return len >= n && std::strncmp(body, prefix, n) == 0;
}

// Hex value of the VNERR code ("VNERR,0C" -> 12), or -1.
int vnerr_code(const char* body, size_t len) {
    int v = 0, digits = 0;
    for (size_t i = 6; i < len; ++i) {
        const char c = body[i];
        int d;
        if (c >= '0' && c <= '9') d = c - '0';
        else if (c >= 'A' && c <= 'F') d = c - 'A' + 10;
        else if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
        else break;
        v = v * 16 + d;
        ++digits;
    }
    return digits ? v : -1;
}

constexpr int kErrInsufficientBaud = 0x0C;
}  // namespace

uint32_t Vn100Configurator::probe_timeout_us() const {
    // the sensor answers a read within about a millisecond; the reply itself (up to kProbeReply
    // characters) takes 10 bits a character at the baud being tried: twice that plus 5 ms, and
    // never more than the configured reply time-out
    const uint32_t t = 5000u + uint32_t(2ull * kProbeReply * 10u * 1000000u / uart_baud_);
    return t < timeout_us_ ? t : timeout_us_;
}

bool Vn100Configurator::rate_fits(uint16_t rate_div, uint32_t baud) {
    if (rate_div == 0) return false;
    // bits per second of the output: kPacketBytes * 10 bits at 800 / rate_div Hz
    return uint64_t(kPacketBytes) * 10u * 800u <= uint64_t(baud) * rate_div;
}

void Vn100Configurator::configure(uint16_t rate_div, uint16_t reply_timeout_ms, uint16_t max_retries,
                                  uint32_t ins_baud) {
    rate_div_ = rate_div;
    timeout_us_ = uint32_t(reply_timeout_ms) * 1000u;
    max_retries_ = max_retries;
    ins_baud_ = ins_baud;
    reset();
}

void Vn100Configurator::reset() {
    state_ = InsState::Configuring;
    started_ = false;
    waiting_ = false;
    send_now_ = false;
    step_ = Step::Probe;
    attempt_fails_ = attempt_errs_ = 0;
    idle_ = false;
    hold_ = false;
    have_sample_ = false;
    retries_ = 0;
    probe_ = 0;
    uart_baud_ = ins_baud_;
    found_baud_ = 0;
    port_ = 0;
    try_port_ = 1;
    model_[0] = '\0';
    save_requested_ = false;
    saved_ = false;
}

void Vn100Configurator::restart(uint64_t now_us) {
    state_ = InsState::Configuring;
    started_ = true;
    begin(now_us);
}

bool Vn100Configurator::request_save() {
    if (state_ != InsState::Ok) return false;
    save_requested_ = true;
    go(Step::Save);
    return true;
}

size_t Vn100Configurator::format(char* out, size_t cap) const {
    if (cap < 40) return 0;
    size_t p = 0;
    out[p++] = '$';
    switch (step_) {
        case Step::Probe: p = append(out, cap, p, "VNRRG,01"); break;
        case Step::Baud:
            p = append(out, cap, p, "VNWRG,05,");
            p = append_uint(out, cap, p, ins_baud_);
            break;
        case Step::Ascii: p = append(out, cap, p, "VNWRG,06,0"); break;
        case Step::Output:
            p = append(out, cap, p, "VNWRG,75,");
            p = append_uint(out, cap, p, try_port_);
            p = append(out, cap, p, ",");
            p = append_uint(out, cap, p, rate_div_);
            p = append(out, cap, p, ",01,0029");
            break;
        case Step::Save: p = append(out, cap, p, "VNWNV"); break;
        default: return 0;
    }
    const uint8_t x = vn100_xor8(reinterpret_cast<const uint8_t*>(out + 1), p - 1);
    static const char hex[] = "0123456789ABCDEF";
    const char tail[6] = {'*', hex[x >> 4], hex[x & 15], '\r', '\n', '\0'};
    p = append(out, cap, p, tail);
    return p;
}

void Vn100Configurator::begin(uint64_t now_us) {
    (void)now_us;
    probe_ = 0;
    uart_baud_ = ins_baud_;
    found_baud_ = 0;
    port_ = 0;
    try_port_ = 1;
    have_sample_ = false;
    idle_ = hold_ = false;
    go(Step::Probe);
}

void Vn100Configurator::go(Step s) {
    step_ = s;
    attempt_fails_ = attempt_errs_ = 0;
    waiting_ = false;
    send_now_ = s != Step::WaitSample && s != Step::Idle;
}

void Vn100Configurator::give_up(uint64_t now_us, InsState st) {
    state_ = st;
    waiting_ = send_now_ = false;
    idle_ = true;
    hold_ = st == InsState::RateExceedsBaud;
    restart_at_us_ = now_us + kRestartUs;
    step_ = Step::Idle;
}

void Vn100Configurator::next_probe(uint64_t now_us) {
    // no reply at this baud: the next one (ins_baud first, then kBauds without it)
    for (;;) {
        ++probe_;
        if (probe_ > kNumBauds) {
            give_up(now_us, InsState::NotAnswering);
            return;
        }
        if (kBauds[probe_ - 1] != ins_baud_) break;
    }
    uart_baud_ = kBauds[probe_ - 1];
    go(Step::Probe);
}

void Vn100Configurator::fail_attempt(uint64_t now_us, bool rejected) {
    waiting_ = false;
    if (step_ == Step::Probe && !rejected) {
        next_probe(now_us);
        return;
    }
    if (rejected) ++attempt_errs_; else ++attempt_fails_;
    if (uint32_t(attempt_fails_) + attempt_errs_ > max_retries_) {
        give_up(now_us, (attempt_errs_ > 0 && attempt_errs_ >= attempt_fails_) ? InsState::ConfigRejected
                                                                               : InsState::NotAnswering);
        return;
    }
    ++retries_;
    send_now_ = true;
}

size_t Vn100Configurator::poll(uint64_t now_us, char* out, size_t cap) {
    if (!started_) {
        started_ = true;
        begin(now_us);
    }
    if (state_ == InsState::Ok && step_ == Step::Idle) {
        if (have_sample_ && now_us - last_sample_us_ > kLostUs) {
            state_ = InsState::NotAnswering;
            begin(now_us);
        } else {
            return 0;
        }
    }
    if (idle_) {
        if (hold_ || now_us < restart_at_us_) return 0;
        begin(now_us);
    }
    if (step_ == Step::WaitSample) {
        if (now_us - sent_us_ < kPortWaitUs) return 0;
        // no sample: the other serial port is the wired one
        if (try_port_ == 1) {
            try_port_ = 2;
            go(Step::Output);
        } else {
            give_up(now_us, InsState::NotAnswering);
            return 0;
        }
    }
    if (waiting_ && now_us - sent_us_ >= (step_ == Step::Probe ? probe_timeout_us() : timeout_us_))
        fail_attempt(now_us, false);
    if (send_now_ && !idle_) {
        send_now_ = false;
        waiting_ = true;
        sent_us_ = now_us;
        return format(out, cap);
    }
    return 0;
}

void Vn100Configurator::on_line(const char* body, size_t len, uint64_t now_us) {
    if (!waiting_) return;
    if (starts_with(body, len, "VNERR,")) {
        if (step_ == Step::Output && vnerr_code(body, len) == kErrInsufficientBaud) {
            // The rate fits ins_baud (checked), which the port we talk through runs at: port 1
            // refusing it is the other, unwired port at a lower baud. Port 2 refusing it too
            // means the sensor's own limit is lower than ours.
            if (try_port_ == 1) {
                try_port_ = 2;
                go(Step::Output);
            } else {
                give_up(now_us, InsState::RateExceedsBaud);
            }
            return;
        }
        if (step_ == Step::Probe) {
            // it answered at this baud (e.g. a reply to something else): found, model unknown
            found_baud_ = uart_baud_;
        }
        fail_attempt(now_us, true);
        return;
    }
    switch (step_) {
        case Step::Probe:
            if (!starts_with(body, len, "VNRRG,01,") && !starts_with(body, len, "VNRRG,1,")) return;
            {
                const char* m = std::strchr(body + 6, ',') + 1;
                size_t n = len - size_t(m - body);
                if (n > sizeof model_ - 1) n = sizeof model_ - 1;
                std::memcpy(model_, m, n);
                model_[n] = '\0';
            }
            found_baud_ = uart_baud_;
            waiting_ = false;
            if (!rate_fits(rate_div_, ins_baud_)) {
                give_up(now_us, InsState::RateExceedsBaud);
            } else {
                go(found_baud_ == ins_baud_ ? Step::Ascii : Step::Baud);
            }
            return;
        case Step::Baud:
            if (!starts_with(body, len, "VNWRG,05")) return;
            uart_baud_ = ins_baud_;  // the sensor switched after its reply
            go(Step::Ascii);
            return;
        case Step::Ascii:
            if (!starts_with(body, len, "VNWRG,06")) return;
            go(Step::Output);
            return;
        case Step::Output:
            if (!starts_with(body, len, "VNWRG,75")) return;
            go(Step::WaitSample);
            sent_us_ = now_us;
            return;
        case Step::Save:
            if (!starts_with(body, len, "VNWNV")) return;
            saved_ = true;
            save_requested_ = false;
            go(Step::Idle);
            return;
        default: return;
    }
}

void Vn100Configurator::on_sample(uint64_t now_us) {
    have_sample_ = true;
    last_sample_us_ = now_us;
    if (step_ == Step::WaitSample) {
        port_ = try_port_;
        state_ = InsState::Ok;
        go(Step::Idle);
    }
}

}  // namespace rfv
