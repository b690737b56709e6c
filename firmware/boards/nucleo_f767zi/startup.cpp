// Startup for the STM32F767ZI: vector table, Reset_Handler (VTOR, FPU on, I- and D-cache on,
// .data copy, .bss zero, static constructors, main). Interrupt numbers: RM0410 vector table; handlers not defined here are
// weak aliases of Default_Handler.
#include <cstdint>

extern "C" {
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);
int main();
void Reset_Handler();
void Default_Handler();
void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void HardFault_Handler() __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler() __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler() __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler() __attribute__((weak, alias("Default_Handler")));
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
void DMA1_Stream6_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void USART2_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void TIM6_DAC_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void USART6_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void EXTI0_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void EXTI1_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void EXTI3_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void EXTI15_10_IRQHandler() __attribute__((weak, alias("Default_Handler")));
}

using Handler = void (*)();

// Word 0: initial stack pointer; then 15 system exceptions and 110 external interrupts.
struct VectorTable {
    uint32_t* sp;
    Handler h[15 + 110];
};

constexpr int irq(int n) { return 15 + n; }  // index of external interrupt n in h[]

constexpr VectorTable make_vectors() {
    VectorTable t{&_estack, {}};
    t.h[0] = Reset_Handler;
    t.h[1] = NMI_Handler;
    t.h[2] = HardFault_Handler;
    t.h[3] = MemManage_Handler;
    t.h[4] = BusFault_Handler;
    t.h[5] = UsageFault_Handler;
    t.h[10] = SVC_Handler;
    t.h[11] = Default_Handler;  // DebugMonitor
    t.h[13] = PendSV_Handler;
    t.h[14] = SysTick_Handler;
    for (int i = 0; i < 110; ++i) t.h[irq(i)] = Default_Handler;
    t.h[irq(6)] = EXTI0_IRQHandler;
    t.h[irq(7)] = EXTI1_IRQHandler;
    t.h[irq(9)] = EXTI3_IRQHandler;
    t.h[irq(40)] = EXTI15_10_IRQHandler;
    t.h[irq(17)] = DMA1_Stream6_IRQHandler;
    t.h[irq(38)] = USART2_IRQHandler;
    t.h[irq(54)] = TIM6_DAC_IRQHandler;
    t.h[irq(71)] = USART6_IRQHandler;
    return t;
}

__attribute__((section(".isr_vector"), used)) const VectorTable g_vectors = make_vectors();

extern "C" void Default_Handler() {
    for (;;) {
        // An interrupt without a handler: the independent watchdog resets the MCU (reported as
        // a WATCHDOG reset). The fault exceptions have their own handlers (fault_record.cpp).
    }
}

namespace {
inline volatile uint32_t& scb(uint32_t addr) { return *reinterpret_cast<volatile uint32_t*>(addr); }

// Cortex-M7 data cache on (ARMv7-M ARM B2.2.7 cache maintenance; Cortex-M7 TRM "Cache
// maintenance operations"): select the L1 data cache (CSSELR = 0), invalidate every set and way
// (DCISW, 32-byte lines: set at bit 5, way at bit 30), then CCR.DC. The DMA buffer and the
// stack live in DTCM, which the cache does not serve, so no clean/invalidate is needed for DMA.
void dcache_enable() {
    scb(0xE000ED84u) = 0;  // CSSELR: level 1 data cache
    __asm volatile("dsb" ::: "memory");
    const uint32_t ccsidr = scb(0xE000ED80u);
    const uint32_t sets = ((ccsidr >> 13) & 0x7FFFu) + 1u, ways = ((ccsidr >> 3) & 0x3FFu) + 1u;
    for (uint32_t s = 0; s < sets; ++s)
        for (uint32_t w = 0; w < ways; ++w) scb(0xE000EF60u) = (s << 5) | (w << 30);  // DCISW
    __asm volatile("dsb" ::: "memory");
    scb(0xE000ED14u) |= 1u << 16;  // CCR.DC
    __asm volatile("dsb\n isb" ::: "memory");
}
}  // namespace

extern "C" void Reset_Handler() {
    // VTOR: the vector table at its link address (ARMv7-M ARM B3.2.5), not the boot alias at 0.
    scb(0xE000ED08u) = reinterpret_cast<uint32_t>(&g_vectors);
    __asm volatile("dsb" ::: "memory");
    // FPU: CP10 and CP11 full access before any floating-point code (SCB->CPACR).
    *reinterpret_cast<volatile uint32_t*>(0xE000ED88u) |= (0xFu << 20);
    __asm volatile("dsb\n isb" ::: "memory");
    // Cortex-M7 instruction cache on (invalidate, then SCB->CCR.IC): code runs from flash over
    // AXIM at 0x08000000, which the ART accelerator does not serve, so without the I-cache every
    // new flash line costs the 7 wait states.
    *reinterpret_cast<volatile uint32_t*>(0xE000EF50u) = 0;  // ICIALLU
    __asm volatile("dsb\n isb" ::: "memory");
    *reinterpret_cast<volatile uint32_t*>(0xE000ED14u) |= 1u << 17;  // CCR.IC
    __asm volatile("dsb\n isb" ::: "memory");
    dcache_enable();
    uint32_t* src = &_sidata;
    for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    for (auto* f = __init_array_start; f < __init_array_end; ++f) (*f)();
    main();
    for (;;) {
    }
}
