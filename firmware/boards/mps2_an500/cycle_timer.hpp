// Instruction counter for QEMU's `-icount`: CMSDK APB timer 0 (0x40000000) as a free-running
// 32-bit down-counter at the 25 MHz peripheral clock (40 ns per count).
//
// With `-icount shift=N` QEMU advances virtual time by exactly 2^N ns per guest instruction and
// the timer counts virtual time, so the counts between two reads are a deterministic function of
// the instructions executed between them: instructions = counts * 40 / 2^N. emulate.py runs with
// shift=8 (256 ns per instruction, 6.4 counts per instruction), which makes one measurement
// exact to a fraction of an instruction (tests/emulation/test_instruction_counter.py checks it on
// loops of known length). At shift=0 a count would be 40 instructions.
//
// Why not SysTick: it is 24 bits wide, 2^24 counts = 2.6 M instructions at shift=8, and
// COUNTFLAG cannot tell one wrap from two; 32 bits give 671 M instructions per measurement.
// On real hardware none of this holds (the timer counts bus cycles); the runner is for QEMU only.
#pragma once

#include <cstdint>

namespace rfv::mps2 {

class CycleTimer {
public:
    static constexpr std::uint32_t kHz = 25000000u;  // mps2-an500 PCLK
    static void start();
    static std::uint32_t now() { return *reinterpret_cast<volatile std::uint32_t*>(kBase + 0x04u); }
    // Counts elapsed between two now() values (down-counter, wraps at 2^32).
    static std::uint32_t elapsed(std::uint32_t from, std::uint32_t to) { return from - to; }

private:
    static constexpr std::uintptr_t kBase = 0x40000000u;  // CMSDK APB timer 0
};

}  // namespace rfv::mps2
