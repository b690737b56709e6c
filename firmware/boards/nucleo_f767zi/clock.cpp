// 216 MHz clock tree (RM0410 Sec. 5): HSE in bypass mode from the ST-LINK's 8 MHz MCO, PLL
// M = 4 (2 MHz VCO input), N = 216 (432 MHz VCO), P = 2 (216 MHz SYSCLK), Q = 9 (48 MHz);
// voltage scale 1 with over-drive (required above 180 MHz), 7 flash wait states (2.7-3.6 V),
// ART accelerator and prefetch on; AHB /1, APB1 /4 = 54 MHz, APB2 /2 = 108 MHz.
// The HSE wait has a time-out (kHseTimeoutLoops, > 10 ms at the 16 MHz HSI the MCU runs on
// until the switch; the ST-LINK's MCO is there within microseconds of power-up, a crystal
// within 2 ms): without the MCO (ST-LINK part unpowered or cut off) the PLL runs from the HSI
// with M = 8 for the same 2 MHz VCO input, and the board says so (Health clock_source).
#include "clock.hpp"

#include "regs.hpp"

namespace board {

namespace {
constexpr uint32_t kHseTimeoutLoops = 100000;  // ~4 cycles a loop at 16 MHz: ~25 ms, within the IWDG's 69 ms
}

bool clock_init() {
    using namespace reg;
    RCC->CR |= 1u << 18;  // HSEBYP (writable only while HSE is off: RM0410), then
    RCC->CR |= 1u << 16;  // HSEON
    uint32_t n = 0;
    while (!(RCC->CR & (1u << 17)) && n < kHseTimeoutLoops) ++n;  // HSERDY
    const bool hse = (RCC->CR & (1u << 17)) != 0;
    if (!hse) {
        RCC->CR &= ~(1u << 16);            // HSEON off: PLLSRC = HSI below
    }
    RCC->APB1ENR |= APB1_PWR;
    PWR->CR1 = (PWR->CR1 & ~(3u << 14)) | (3u << 14);  // VOS = scale 1
    RCC->PLLCFGR = (hse ? 4u : 8u)   // PLLM: 2 MHz VCO input from 8 MHz HSE or 16 MHz HSI
                   | (216u << 6)     // PLLN
                   | (0u << 16)      // PLLP = /2
                   | ((hse ? 1u : 0u) << 22)  // PLLSRC = HSE or HSI
                   | (9u << 24)      // PLLQ
                   | (2u << 28);     // PLLR = 2 (its reset value; 0 is invalid, DSI only)
    RCC->CR |= 1u << 24;             // PLLON
    while (!(RCC->CR & (1u << 25))) {  // PLLRDY
    }
    PWR->CR1 |= 1u << 16;            // ODEN
    while (!(PWR->CSR1 & (1u << 16))) {  // ODRDY
    }
    PWR->CR1 |= 1u << 17;            // ODSWEN
    while (!(PWR->CSR1 & (1u << 17))) {  // ODSWRDY
    }
    FLASH->ACR = 7u | (1u << 8) | (1u << 9);  // LATENCY 7 WS, PRFTEN, ARTEN
    while ((FLASH->ACR & 0xFu) != 7u) {
    }
    RCC->CFGR = (RCC->CFGR & ~((0xFu << 4) | (7u << 10) | (7u << 13) | 3u))
                | (0u << 4)      // HPRE /1
                | (5u << 10)     // PPRE1 /4
                | (4u << 13)     // PPRE2 /2
                | 2u;            // SW = PLL
    while (((RCC->CFGR >> 2) & 3u) != 2u) {  // SWS = PLL
    }
    return hse;
}

}  // namespace board
