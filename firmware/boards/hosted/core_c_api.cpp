// Implementation of the C ABI (core/include/rfv/core_c_api.h) over rfv::Core.
// Hosted build (build/host/librfv_core.so): rfv_core_create() allocates with operator new, once per
// core, before any tick (the only allocation). On a target without a heap (RFV_STATIC_CORES
// defined to N) the cores come from a static pool of N instead.
#include <new>

#include "rfv/config.hpp"
#include "rfv/core.hpp"
#include "rfv/core_c_api.h"
#include "board_period.h"

struct rfv_core {
    explicit rfv_core(const rfv::Config& c) : core(c) {}
    rfv::Core core;
};

static_assert(sizeof(rfv_state) == 216, "rfv_state layout is part of the ABI");
static_assert(sizeof(rfv_link_state) == 32, "rfv_link_state layout is part of the ABI");
static_assert(sizeof(void*) != 8 || sizeof(rfv_board_period_io) == 120,
              "rfv_board_period_io layout: host/rfv/firmware/core.py BoardPeriodIO");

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

}  // extern "C"

extern "C" {

static_assert(sizeof(rfv_board_health) == 44, "rfv_board_health layout is part of the ABI");

void rfv_core_set_board_health(rfv_core* core, const rfv_board_health* health) {
    if (core && health) core->core.set_board_health(*health);
}

uint32_t rfv_core_ins_uart_baud(const rfv_core* core) { return core ? core->core.ins_uart_baud() : 0u; }

int rfv_core_take_fault_clear(rfv_core* core) { return core && core->core.take_fault_clear() ? 1 : 0; }

}  // extern "C"
