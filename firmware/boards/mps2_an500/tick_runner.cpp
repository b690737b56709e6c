// Tick runner for QEMU mps2-an500: replays a recorded tick file into the real firmware core.
//
// Input: the tick file (format: host/rfv/firmware/tickfile.py, version 1), loaded by QEMU into
// PSRAM at 0x60000000 with `-device loader,file=TICKS,addr=0x60000000,force-raw=on`, and an
// optional 16-byte run-options block at 0x60FFFFF0 (kOptions*, written with
// `-device loader,addr=...,data=...,data-len=4`). Every record is one C-ABI call into the core
// (core_c_api.h), made here exactly as host/rfv/firmware/tickfile.py:replay_host makes it into
// the host library.
//
// Output:
//   UART0 (0x40004000): every byte rfv_core_take_radio_tx() returned: the radio stream.
//   UART1 (0x40005000): the cost side channel (binary, little-endian):
//       preamble  "RFVC" u16 version=1 u16 0 u32 timer_hz u32 overhead_counts
//                 u32 loop_a_counts u32 loop_b_counts (calibration: a loop of kLoopA resp.
//                 kLoopB iterations of 2 instructions each, measured like a core call)
//       per TICK  for each call class (kClassFeed, kClassPoll, kClassTick, kClassTake,
//                 kClassReset): u32 counts, u16 calls; then u32 cycle_instructions, the
//                 cycle's instructions as passed to rfv_core_cpu_sample in measured mode
//                 (cycle_instructions(), 0 without ns_per_insn)              (34 bytes)
//       trailer   "RFVE" u32 ticks u32 records u32 stack_used u32 stack_size
//                 u32 ns_per_insn (as given in the options, 0 if none)
//     Counts are timer counts (CMSDK timer 0, 25 MHz, virtual time) spent inside the core calls
//     of one cycle: every call after the previous TICK record up to and including this one,
//     summed per class over `calls` measurements. overhead_counts is one empty measurement
//     (subtract it per call). Under -icount shift=N: instructions = counts * 40 / 2^N
//     (cycle_timer.hpp).
//   UART2 (0x40006000): every byte rfv_core_take_ins_tx() returned (what goes to the VN-100).
//   UART3 (0x40007000): with option flag kFlagStates, the rfv_state snapshot (216 bytes, as
//     rfv_core_get_state() fills it) after every tick, for comparing unquantised estimates.
//   Exit status (semihosting): exit_status.hpp.
//
// CPU samples: in mode kModeRecorded (default) the recorded CPU_SAMPLE records are passed to
// rfv_core_cpu_sample() unchanged, so Status.cpu_load matches the host replay byte for byte. In
// kModeMeasured they are skipped and after every tick the runner calls
// rfv_core_cpu_sample(cycle instructions, period_us * 216): the STM32F767's cycles per period
// at 216 MHz, with instructions standing in for cycles (docs/emulation.md says by how much that
// may err).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "cmsdk_uart.hpp"
#include "cycle_timer.hpp"
#include "exit_status.hpp"
#include "rfv/core_c_api.h"
#include "semihosting.hpp"

extern "C" {
extern const std::uint8_t __ticks_start[];
extern std::uint32_t __stack_bottom[];
extern std::uint32_t __stack_top[];
}

namespace {

using namespace rfv::mps2;

// Tick-file format (tickfile.py).
constexpr char kMagic[8] = {'R', 'F', 'V', 'T', 'I', 'C', 'K', '\0'};
constexpr std::uint16_t kVersion = 1;
constexpr std::uint32_t kHeaderFixed = 32;
constexpr std::uint32_t kConfigSize = 104;
constexpr std::uint8_t kOpFeedIns = 0x01, kOpFeedRadio = 0x02, kOpPoll = 0x03, kOpTick = 0x04,
                       kOpTakeRadioTx = 0x05, kOpTakeInsTx = 0x06, kOpCpuSample = 0x07, kOpReset = 0x08,
                       kOpBoardHealth = 0x09;
static_assert(sizeof(rfv_config) == kConfigSize, "tick file carries one rfv_config");

// Run options at the top of PSRAM (16 MiB at 0x60000000), four u32: magic, mode (kMode*),
// ns per instruction (2^shift of -icount, needed by kModeMeasured), flags (kFlag*).
constexpr std::uintptr_t kOptionsAddr = 0x60FFFFF0u;
constexpr std::uint32_t kOptionsMagic = 0x4F564652u;  // "RFVO"
constexpr std::uint32_t kTicksCapacity = 0x00FFFFF0u;
constexpr std::uint32_t kModeRecorded = 0, kModeMeasured = 1;
constexpr std::uint32_t kFlagStates = 1u << 0;

constexpr std::uint32_t kStm32CyclesPerUs = 216;  // STM32F767 at 216 MHz
constexpr std::uint32_t kStackPaint = 0xC0FFEE11u;

const CmsdkUart kRadioUart(kUart0Base);
const CmsdkUart kCostUart(kUart1Base);
const CmsdkUart kInsUart(kUart2Base);
const CmsdkUart kStateUart(kUart3Base);

std::uint8_t g_take_buf[0x10000];

template <class T>
T load(const std::uint8_t* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

void put_u16(const CmsdkUart& u, std::uint16_t v) {
    u.put(static_cast<std::uint8_t>(v));
    u.put(static_cast<std::uint8_t>(v >> 8));
}

void put_u32(const CmsdkUart& u, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u.put(static_cast<std::uint8_t>(v >> (8 * i)));
}

// Timer counts spent in f(); the reads bracket the call as tightly as the compiler allows.
template <class F>
[[gnu::always_inline]] inline std::uint32_t measure(F&& f) {
    const std::uint32_t a = CycleTimer::now();
    f();
    const std::uint32_t b = CycleTimer::now();
    return CycleTimer::elapsed(a, b);
}

[[gnu::noinline]] void paint_stack() {
    std::uint32_t* sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (std::uint32_t* p = __stack_bottom; p < sp - 64; ++p) *p = kStackPaint;
}

std::uint32_t stack_used() {
    const std::uint32_t* p = __stack_bottom;
    while (p < __stack_top && *p == kStackPaint) ++p;
    return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                      reinterpret_cast<std::uintptr_t>(p));
}

[[noreturn]] void fail(std::uint32_t status) { semihost_exit(status); }

constexpr std::uint32_t kLoopA = 1000, kLoopB = 3000;

// Instructions in `counts` timer counts of `calls` measurements, without their overhead,
// rounded half up: (counts - calls * overhead) * 40 ns / ns_per_insn. emulate.py computes the
// same (counts_to_instructions) and checks that both agree.
std::uint32_t cycle_instructions(std::uint32_t counts, std::uint32_t calls, std::uint32_t overhead,
                                 std::uint32_t ns_per_insn) {
    if (ns_per_insn == 0) return 0;
    const std::uint32_t bare = counts - std::min<std::uint32_t>(counts, overhead * calls);
    const std::uint64_t ns = static_cast<std::uint64_t>(bare) * (1000000000u / CycleTimer::kHz);
    return static_cast<std::uint32_t>((ns + ns_per_insn / 2) / ns_per_insn);
}

// Call classes of the cost channel, in record order.
enum Class : int { kClassFeed, kClassPoll, kClassTick, kClassTake, kClassReset, kClasses };

// Exactly 2 instructions per iteration (subs, bne): a known instruction count for calibration.
[[gnu::noinline]] void known_loop(std::uint32_t n) {
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");
}

// The run options at kOptionsAddr, or the defaults when the block is absent.
struct RunOptions {
    std::uint32_t mode = kModeRecorded;
    std::uint32_t ns_per_insn = 0;
    std::uint32_t flags = 0;
};

RunOptions read_options() {
    RunOptions o;
    const auto* opt = reinterpret_cast<const std::uint8_t*>(kOptionsAddr);
    if (load<std::uint32_t>(opt) == kOptionsMagic) {
        o.mode = load<std::uint32_t>(opt + 4);
        o.ns_per_insn = load<std::uint32_t>(opt + 8);
        o.flags = load<std::uint32_t>(opt + 12);
        if (o.mode > kModeMeasured || (o.mode == kModeMeasured && o.ns_per_insn == 0)) fail(kExitBadFile);
    }
    return o;
}

// The tick file's header, checked: its configuration and where the records are.
struct TickFile {
    rfv_config cfg;
    const std::uint8_t* body;
    std::uint32_t body_len;
    std::uint32_t n_ticks;
};

TickFile open_tick_file(const std::uint8_t* f) {
    if (std::memcmp(f, kMagic, sizeof kMagic) != 0) fail(kExitBadMagic);
    if (load<std::uint16_t>(f + 8) != kVersion) fail(kExitBadVersion);
    const std::uint32_t header_size = load<std::uint16_t>(f + 10);
    TickFile t;
    t.body_len = load<std::uint32_t>(f + 12);
    t.n_ticks = load<std::uint32_t>(f + 16);
    if (load<std::uint16_t>(f + 24) != kConfigSize || load<std::uint32_t>(f + 28) != RFV_CORE_API_VERSION ||
        header_size < kHeaderFixed + kConfigSize || header_size + t.body_len > kTicksCapacity) {
        fail(kExitBadFile);
    }
    std::memcpy(&t.cfg, f + kHeaderFixed, sizeof t.cfg);
    if (rfv_config_check(&t.cfg) != nullptr) fail(kExitBadConfig);
    t.body = f + header_size;
    return t;
}

// Cost channel preamble: the timer rate, one empty measurement and the two calibration loops.
// Returns the empty measurement's counts (the per-call overhead).
std::uint32_t write_preamble() {
    const std::uint32_t overhead = measure([] {});
    kCostUart.write(reinterpret_cast<const std::uint8_t*>("RFVC"), 4);
    put_u16(kCostUart, 1);
    put_u16(kCostUart, 0);
    put_u32(kCostUart, CycleTimer::kHz);
    put_u32(kCostUart, overhead);
    put_u32(kCostUart, measure([] { known_loop(kLoopA); }));
    put_u32(kCostUart, measure([] { known_loop(kLoopB); }));
    return overhead;
}

// Cost channel trailer.
void write_trailer(std::uint32_t ticks, std::uint32_t records, std::uint32_t ns_per_insn) {
    kCostUart.write(reinterpret_cast<const std::uint8_t*>("RFVE"), 4);
    put_u32(kCostUart, ticks);
    put_u32(kCostUart, records);
    put_u32(kCostUart, stack_used());
    put_u32(kCostUart, static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                                  reinterpret_cast<std::uintptr_t>(__stack_bottom)));
    put_u32(kCostUart, ns_per_insn);
}

// Replays the records into one core: each record is one C-ABI call, timed into its call class;
// a TICK record closes the cycle (its costs to the cost channel, the measured CPU sample, the
// state snapshot).
class Replay {
public:
    Replay(rfv_core* core, const TickFile& file, const RunOptions& opt, std::uint32_t overhead)
        : core_(core),
          opt_(opt),
          overhead_(overhead),
          period_cycles_(file.cfg.period_us * kStm32CyclesPerUs),
          p_(file.body),
          end_(file.body + file.body_len) {}

    void run() {
        while (p_ < end_) {
            const std::uint8_t op = *p_++;
            ++records_;
            switch (op) {
                case kOpFeedIns:
                case kOpFeedRadio:
                    feed(op);
                    break;
                case kOpPoll:
                    poll();
                    break;
                case kOpTick:
                    tick();
                    break;
                case kOpTakeRadioTx:
                case kOpTakeInsTx:
                    take(op);
                    break;
                case kOpCpuSample:
                    cpu_sample();
                    break;
                case kOpReset:
                    account(kClassReset, measure([&] { rfv_core_reset(core_); }));
                    break;
                case kOpBoardHealth:
                    board_health();
                    break;
                default:
                    fail(kExitBadFile);
            }
        }
    }

    std::uint32_t ticks() const { return ticks_; }
    std::uint32_t records() const { return records_; }

private:
    void need(std::uint32_t n) const {
        if (static_cast<std::uint32_t>(end_ - p_) < n) fail(kExitBadFile);
    }

    void account(Class c, std::uint32_t n) {
        counts_[c] += n;
        ++calls_[c];
    }

    // FEED_INS / FEED_RADIO: u16 length, the bytes.
    void feed(std::uint8_t op) {
        need(2);
        const std::uint16_t n = load<std::uint16_t>(p_);
        p_ += 2;
        need(n);
        const std::uint8_t* data = p_;
        p_ += n;
        rfv_core* core = core_;
        account(kClassFeed, op == kOpFeedIns ? measure([&] { rfv_core_feed_ins(core, data, n); })
                                             : measure([&] { rfv_core_feed_radio(core, data, n); }));
    }

    // BOARD_HEALTH: the 44 bytes of rfv_board_health (little-endian, as in memory); not timed.
    void board_health() {
        need(sizeof(rfv_board_health));
        rfv_board_health h;
        std::memcpy(&h, p_, sizeof h);
        p_ += sizeof h;
        rfv_core_set_board_health(core_, &h);
    }

    // POLL: u64 now_us.
    void poll() {
        need(8);
        const std::uint64_t now = load<std::uint64_t>(p_);
        p_ += 8;
        rfv_core* core = core_;
        account(kClassPoll, measure([&] { rfv_core_poll(core, now); }));
    }

    // TICK: u64 now_us, u32 enc1, u32 enc2, u8 has_edges, then 2 x (u32 count, u32 time_ns) if 1.
    void tick() {
        need(17);
        const std::uint64_t now = load<std::uint64_t>(p_);
        const std::uint32_t e1 = load<std::uint32_t>(p_ + 8);
        const std::uint32_t e2 = load<std::uint32_t>(p_ + 12);
        const std::uint8_t has_edges = p_[16];
        p_ += 17;
        rfv_edge_capture edges[2];
        if (has_edges == 1) {
            need(16);
            for (int i = 0; i < 2; ++i) {
                edges[i].count = load<std::uint32_t>(p_ + 8 * i);
                edges[i].time_ns = load<std::uint32_t>(p_ + 8 * i + 4);
            }
            p_ += 16;
        } else if (has_edges != 0) {
            fail(kExitBadFile);
        }
        const rfv_edge_capture* ep = has_edges ? edges : nullptr;
        rfv_core* core = core_;
        account(kClassTick, measure([&] { rfv_core_tick(core, now, e1, e2, ep); }));
        end_cycle();
    }

    // The cycle's costs per class and its instructions to the cost channel; in measured mode
    // those instructions are the core's CPU sample; the state snapshot if asked for.
    void end_cycle() {
        std::uint32_t cycle_counts = 0, cycle_calls = 0;
        for (int c = 0; c < kClasses; ++c) {
            put_u32(kCostUart, counts_[c]);
            put_u16(kCostUart, calls_[c]);
            cycle_counts += counts_[c];
            cycle_calls += calls_[c];
        }
        const std::uint32_t insns =
            cycle_instructions(cycle_counts, cycle_calls, overhead_, opt_.ns_per_insn);
        put_u32(kCostUart, insns);
        if (opt_.mode == kModeMeasured) rfv_core_cpu_sample(core_, insns, period_cycles_);
        if (opt_.flags & kFlagStates) {
            rfv_state st;
            rfv_core_get_state(core_, &st);
            kStateUart.write(reinterpret_cast<const std::uint8_t*>(&st), sizeof st);
        }
        for (int c = 0; c < kClasses; ++c) counts_[c] = calls_[c] = 0;
        ++ticks_;
    }

    // TAKE_RADIO_TX / TAKE_INS_TX: u16 max, u16 got (the recording's; not needed here). The
    // bytes taken go to the radio or the VN-100 UART.
    void take(std::uint8_t op) {
        need(4);
        const std::uint16_t mx = load<std::uint16_t>(p_);
        p_ += 4;
        std::size_t got = 0;
        rfv_core* core = core_;
        account(kClassTake, op == kOpTakeRadioTx
                                ? measure([&] { got = rfv_core_take_radio_tx(core, g_take_buf, mx); })
                                : measure([&] { got = rfv_core_take_ins_tx(core, g_take_buf, mx); }));
        (op == kOpTakeRadioTx ? kRadioUart : kInsUart).write(g_take_buf, got);
    }

    // CPU_SAMPLE: u32 busy, u32 period; passed on in recorded mode only.
    void cpu_sample() {
        need(8);
        const std::uint32_t busy = load<std::uint32_t>(p_);
        const std::uint32_t period = load<std::uint32_t>(p_ + 4);
        p_ += 8;
        if (opt_.mode == kModeRecorded) rfv_core_cpu_sample(core_, busy, period);
    }

    rfv_core* const core_;
    const RunOptions opt_;
    const std::uint32_t overhead_;
    const std::uint32_t period_cycles_;
    const std::uint8_t* p_;
    const std::uint8_t* const end_;
    std::uint32_t ticks_ = 0, records_ = 0;
    std::uint32_t counts_[kClasses] = {};
    std::uint16_t calls_[kClasses] = {};
};

}  // namespace

// The phases of a run: set up the UARTs and the timer, read the options and the tick file,
// create the core, write the cost preamble, replay every record, write the trailer.
int main() {
    paint_stack();
    kRadioUart.init(25000000u / 230400u);
    kCostUart.init(16);
    kInsUart.init(25000000u / 921600u);
    kStateUart.init(16);
    CycleTimer::start();

    const RunOptions opt = read_options();
    const TickFile file = open_tick_file(__ticks_start);
    rfv_core* core = rfv_core_create(&file.cfg);
    if (core == nullptr) fail(kExitBadConfig);

    Replay replay(core, file, opt, write_preamble());
    replay.run();
    if (replay.ticks() != file.n_ticks) fail(kExitBadFile);

    write_trailer(replay.ticks(), replay.records(), opt.ns_per_insn);
    semihost_exit(kExitOk);
}
