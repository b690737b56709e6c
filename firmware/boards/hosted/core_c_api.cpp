// Implementation of the C ABI (core/include/rfv/core_c_api.h) over rfv::Core.
// Hosted build (build/host/librfv_core.so): rfv_core_create() allocates with operator new, once per
// core, before any tick (the only allocation). On a target without a heap (RFV_STATIC_CORES
// defined to N) the cores come from a static pool of N instead.
#include <new>

#include "rfv/allocation.hpp"
#include "rfv/config.hpp"
#include "rfv/control_model.hpp"
#include "rfv/core.hpp"
#include "rfv/core_c_api.h"
#include "board_period.h"
#include "period_rules.hpp"

struct rfv_core {
    explicit rfv_core(const rfv::Config& c) : core(c) {}
    rfv::Core core;
};

static_assert(sizeof(rfv_state) == 216, "rfv_state layout is part of the ABI");
static_assert(sizeof(rfv_control_outputs) == 232, "rfv_control_outputs layout: host/rfv/firmware/core.py");
static_assert(sizeof(rfv_link_state) == 32, "rfv_link_state layout is part of the ABI");
static_assert(sizeof(void*) != 8 || sizeof(rfv_board_period_io) == 120,
              "rfv_board_period_io layout: host/rfv/firmware/core.py BoardPeriodIO");
static_assert(sizeof(rfv_board_run) == 24, "rfv_board_run layout: host/rfv/firmware/core.py BoardRun");

#ifdef RFV_STATIC_CORES
namespace {
alignas(rfv_core) unsigned char g_pool[RFV_STATIC_CORES][sizeof(rfv_core)];
bool g_used[RFV_STATIC_CORES];
}  // namespace
#endif

extern "C" {

uint32_t rfv_core_api_version(void) { return RFV_CORE_API_VERSION; }

void rfv_config_default(rfv_config* out) {
    if (out) *out = rfv::default_config();
}

const char* rfv_config_check(const rfv_config* cfg) {
    if (!cfg) return "no configuration given";
    return rfv::check_config(*cfg);
}

uint32_t rfv_config_hash(const rfv_config* cfg) { return cfg ? rfv::config_hash(*cfg) : 0u; }

rfv_core* rfv_core_create(const rfv_config* cfg) {
    const rfv::Config c = cfg ? *cfg : rfv::default_config();
    if (rfv::check_config(c) != nullptr) return nullptr;
#ifdef RFV_STATIC_CORES
    for (int i = 0; i < RFV_STATIC_CORES; ++i) {
        if (!g_used[i]) {
            g_used[i] = true;
            return new (g_pool[i]) rfv_core(c);
        }
    }
    return nullptr;
#else
    return new (std::nothrow) rfv_core(c);
#endif
}

void rfv_core_destroy(rfv_core* core) {
    if (!core) return;
#ifdef RFV_STATIC_CORES
    for (int i = 0; i < RFV_STATIC_CORES; ++i) {
        if (static_cast<void*>(core) == static_cast<void*>(g_pool[i])) {
            core->~rfv_core();
            g_used[i] = false;
        }
    }
#else
    delete core;
#endif
}

void rfv_core_reset(rfv_core* core) {
    if (core) core->core.reset();
}

void rfv_core_get_config(const rfv_core* core, rfv_config* out) {
    if (core && out) *out = core->core.config();
}

size_t rfv_core_feed_ins(rfv_core* core, const uint8_t* data, size_t len) {
    return (core && data) ? core->core.feed_ins(data, len) : 0;
}

size_t rfv_core_take_ins_tx(rfv_core* core, uint8_t* out, size_t max) {
    return (core && out) ? core->core.take_ins_tx(out, max) : 0;
}

size_t rfv_core_feed_radio(rfv_core* core, const uint8_t* data, size_t len) {
    return (core && data) ? core->core.feed_radio(data, len) : 0;
}

size_t rfv_core_take_radio_tx(rfv_core* core, uint8_t* out, size_t max) {
    return (core && out) ? core->core.take_radio_tx(out, max) : 0;
}

void rfv_core_poll(rfv_core* core, uint64_t now_us) {
    if (core) core->core.poll(now_us);
}

void rfv_core_tick(rfv_core* core, uint64_t now_us, uint32_t enc1_count, uint32_t enc2_count,
                   const rfv_edge_capture* edges) {
    if (core) core->core.tick(now_us, enc1_count, enc2_count, edges);
}

void rfv_core_cpu_sample(rfv_core* core, uint32_t busy_cycles, uint32_t period_cycles) {
    if (core) core->core.cpu_sample(busy_cycles, period_cycles);
}

void rfv_core_get_state(const rfv_core* core, rfv_state* out) {
    if (core && out) core->core.get_state(out);
}

void rfv_core_get_control(const rfv_core* core, rfv_control_outputs* o) {
    if (!core || !o) return;
    const rfv::ControlLoop& c = core->core.control();
    const rfv::ControlRef& r = c.ref();
    const double ref[8] = {r.yF_d, r.yF_dd, r.sigma, r.sigma_d, r.sigma_dd, r.alpha, r.alpha_d, r.alpha_dd};
    const rfv::ControlOut& out = c.out();
    for (int i = 0; i < 8; ++i) o->ref[i] = ref[i];
    for (int i = 0; i < 4; ++i) {
        o->demand[i] = out.demand[i];
        o->achieved[i] = out.achieved[i];
        o->thrust[i] = out.thrust[i];
        o->pwm_us[i] = c.pwm_us()[i];
    }
    for (int i = 0; i < 3; ++i) {
        o->s[i] = out.s[i];
        o->gain[i] = out.gain[i];
    }
    o->arm_state = static_cast<uint8_t>(c.arming().state());
    o->disarm_cause = static_cast<uint8_t>(c.arming().cause());
    o->arm_refusal = static_cast<uint8_t>(c.arming().refusal());
    o->arm_token = c.arming().token();
    o->saturation = out.saturation;
    o->mode = c.mode();
    o->control_status_sent = core->core.control_status_sent();
    o->reserved = 0;
}

void rfv_core_set_control_mode(rfv_core* core, uint8_t mode) {
    if (core) core->core.set_control_mode(mode);
}

void rfv_control_flat_inputs(const double in[8], double FzB, double out[3]) {
    if (!in || !out) return;
    static const rfv::RollingModel m = rfv::default_rolling_model();
    rfv::flat_inputs(m, in[0], in[1], in[2], in[3], in[4], in[5], in[6], in[7], FzB, &out[0], &out[1], &out[2]);
}

uint8_t rfv_control_allocate(const double wrench[4], double thrust_cap, double out[4]) {
    if (!wrench || !out) return 0;
    const rfv::Allocation a = rfv::allocate(wrench, thrust_cap);
    for (int i = 0; i < 4; ++i) out[i] = a.thrust[i];
    return a.saturation;
}

void rfv_core_get_link_state(const rfv_core* core, rfv_link_state* out) {
    if (core && out) core->core.get_link_state(out);
}

size_t rfv_board_period(rfv_core* core, rfv_board_period_io* io) {
    // board_period.h: exactly the board's calls of one period, in order
    if (!io) return 0;
    size_t start = 0;
    for (size_t i = 0; i < io->n_chunks; ++i) {
        rfv_core_feed_ins(core, io->ins + start, io->ends[i] - start);
        rfv_core_poll(core, io->poll_us[i]);
        start = io->ends[i];
    }
    if (io->radio_len > 0) rfv_core_feed_radio(core, io->radio_in, io->radio_len);
    rfv_core_tick(core, io->now_us, io->enc1_count, io->enc2_count, io->edges);
    io->ins_n = rfv_core_take_ins_tx(core, io->ins_out, io->ins_max);
    io->radio_n = io->radio_max > 0 ? rfv_core_take_radio_tx(core, io->radio_out, io->radio_max) : 0;
    return io->radio_n;
}

size_t rfv_board_periods(rfv_core* core, rfv_board_period_io* io, size_t n, rfv_board_run* run) {
    // board_period.h: rfv_board_period per period, the UART credit as the simulated board keeps it
    if (!io || !run) return 0;
    run->stop = RFV_RUN_STOP_NONE;
    run->fault_clear = 0;
    for (size_t k = 0; k < n; ++k) {
        const double credit = run->radio_credit + run->radio_bytes_per_period;
        const int64_t want = static_cast<int64_t>(credit);  // credit >= 0: truncation = floor
        io[k].radio_max = static_cast<size_t>(want);
        const size_t got = rfv_board_period(core, &io[k]);
        run->radio_credit = rfv_hosted::credit_after(credit, got, want);
        if (rfv_hosted::sensor_stop(core, io[k], run)) return k + 1;
        if (run->stop_after_radio && got > 0 && k + 1 < n) {
            run->stop = RFV_RUN_STOP_RADIO;
            return k + 1;
        }
    }
    return n;
}

}  // extern "C"

extern "C" {

static_assert(sizeof(rfv_board_health) == 44, "rfv_board_health layout is part of the ABI");

void rfv_core_set_board_health(rfv_core* core, const rfv_board_health* health) {
    if (core && health) core->core.set_board_health(*health);
}

uint32_t rfv_core_ins_uart_baud(const rfv_core* core) { return core ? core->core.ins_uart_baud() : 0u; }

int rfv_core_take_fault_clear(rfv_core* core) { return core && core->core.take_fault_clear() ? 1 : 0; }

}  // extern "C"
