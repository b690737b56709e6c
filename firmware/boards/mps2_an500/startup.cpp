// Startup for QEMU's mps2-an500 (Cortex-M7): vector table, FPU enable, .data/.bss init,
// C++ constructors, main(), and the exit status through semihosting.
//
// Fault handlers end the emulation with kExitFault + n (n: 0 NMI, 1 HardFault, 2 MemManage,
// 3 BusFault, 4 UsageFault) so that a crash is a clear failure, not a hang.
#include <cstddef>
#include <cstdint>

#include "exit_status.hpp"
#include "semihosting.hpp"

extern "C" {
extern std::uint32_t __data_load[];
extern std::uint32_t __data_start[];
extern std::uint32_t __data_end[];
extern std::uint32_t __bss_start[];
extern std::uint32_t __bss_end[];
extern std::uint32_t __stack_top[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

int main();
[[noreturn]] void Reset_Handler();
void NMI_Handler();
void HardFault_Handler();
void MemManage_Handler();
void BusFault_Handler();
void UsageFault_Handler();
void Default_Handler();
}

namespace {

using rfv::mps2::kExitFault;
using rfv::mps2::semihost_exit;

[[gnu::noinline]] void init_memory_and_run() {
    for (std::uint32_t *src = __data_load, *dst = __data_start; dst < __data_end;) *dst++ = *src++;
    for (std::uint32_t* dst = __bss_start; dst < __bss_end;) *dst++ = 0;
    for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
    for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
    main();
    semihost_exit(rfv::mps2::kExitMainReturned);
}

}  // namespace

extern "C" {

// No floating point may run before the FPU is enabled, so this function only sets the stack,
// enables the FPU (CPACR at 0xE000ED88, CP10 and CP11 full access: ARMv7-M ARM B3.2.20)
// and then calls the rest.
[[gnu::naked, noreturn]] void Reset_Handler() {
    __asm__ volatile(
        "ldr r0, =__stack_top\n"
        "msr msp, r0\n"
        "ldr r0, =0xE000ED88\n"
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n"
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        "b %0\n" ::"i"(init_memory_and_run));
}

void NMI_Handler() { semihost_exit(kExitFault + 0); }
void HardFault_Handler() { semihost_exit(kExitFault + 1); }
void MemManage_Handler() { semihost_exit(kExitFault + 2); }
void BusFault_Handler() { semihost_exit(kExitFault + 3); }
void UsageFault_Handler() { semihost_exit(kExitFault + 4); }
void Default_Handler() { semihost_exit(kExitFault + 5); }

using Vector = void (*)();

// Armv7-M vector table: initial SP, then the 15 system exceptions. No peripheral interrupt is
// enabled (the tick runner polls), so no IRQ entries follow.
[[gnu::section(".isr_vector"), gnu::used]] const Vector kVectorTable[16] = {
    reinterpret_cast<Vector>(__stack_top),
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    Default_Handler,  // SysTick (its interrupt is never enabled)
};

}  // extern "C"
