// Hand-written register definitions (RM0410, STM32F76xxx/77xxx reference manual) for only the
// peripherals the board layer touches. Offsets in comments are byte offsets from the base.
#pragma once

#include <cstdint>

namespace reg {

using r32 = volatile uint32_t;

struct Rcc {            // 0x40023800
    r32 CR;             // 0x00
    r32 PLLCFGR;        // 0x04
    r32 CFGR;           // 0x08
    r32 CIR;            // 0x0C
    r32 AHB1RSTR;       // 0x10
    r32 AHB2RSTR;       // 0x14
    r32 AHB3RSTR;       // 0x18
    r32 _r0;            // 0x1C
    r32 APB1RSTR;       // 0x20
    r32 APB2RSTR;       // 0x24
    r32 _r1[2];         // 0x28
    r32 AHB1ENR;        // 0x30
    r32 AHB2ENR;        // 0x34
    r32 AHB3ENR;        // 0x38
    r32 _r2;            // 0x3C
    r32 APB1ENR;        // 0x40
    r32 APB2ENR;        // 0x44
    r32 _r3[11];        // 0x48..0x70
    r32 CSR;            // 0x74
    r32 _r4[5];         // 0x78..0x88
    r32 DCKCFGR1;       // 0x8C
    r32 DCKCFGR2;       // 0x90
};
static_assert(sizeof(Rcc) == 0x94, "RCC layout");

struct Pwr {            // 0x40007000
    r32 CR1;            // 0x00: VOS[15:14], ODEN 16, ODSWEN 17
    r32 CSR1;           // 0x04: ODRDY 16, ODSWRDY 17
};

struct Flash {          // 0x40023C00
    r32 ACR;            // 0x00: LATENCY[3:0], PRFTEN 8, ARTEN 9
};

struct Gpio {           // GPIOA 0x40020000 + 0x400 per port
    r32 MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2];
};

struct Tim {            // TIM2 0x40000000, TIM3 0x40000400, TIM4 0x40000800, TIM5 0x40000C00, TIM6 0x40001000
    r32 CR1;            // 0x00
    r32 CR2;            // 0x04: MMS[6:4], TI1S 7
    r32 SMCR;           // 0x08: SMS[2:0] (+bit 16), TS[6:4]
    r32 DIER;           // 0x0C
    r32 SR;             // 0x10
    r32 EGR;            // 0x14
    r32 CCMR1;          // 0x18
    r32 CCMR2;          // 0x1C
    r32 CCER;           // 0x20
    r32 CNT;            // 0x24
    r32 PSC;            // 0x28
    r32 ARR;            // 0x2C
    r32 RCR;            // 0x30
    r32 CCR1;           // 0x34
    r32 CCR2;           // 0x38
};
static_assert(sizeof(Tim) == 0x3C, "TIM layout");

// Advanced-control timer TIM1 (RM0410 Sec. 23.4, register map 23.4.23): the general timer layout
// plus CCR3, CCR4 and BDTR (MOE: main output enable, needed for any output of TIM1).
struct AdvTim {         // TIM1 0x40010000
    r32 CR1;            // 0x00: CEN 0, ARPE 7
    r32 CR2;            // 0x04
    r32 SMCR;           // 0x08
    r32 DIER;           // 0x0C
    r32 SR;             // 0x10
    r32 EGR;            // 0x14: UG 0
    r32 CCMR1;          // 0x18: OC1M[6:4], OC1PE 3; OC2M[14:12], OC2PE 11
    r32 CCMR2;          // 0x1C: the same for CH3, CH4
    r32 CCER;           // 0x20: CC1E 0, CC2E 4, CC3E 8, CC4E 12
    r32 CNT;            // 0x24
    r32 PSC;            // 0x28
    r32 ARR;            // 0x2C
    r32 RCR;            // 0x30
    r32 CCR1;           // 0x34
    r32 CCR2;           // 0x38
    r32 CCR3;           // 0x3C
    r32 CCR4;           // 0x40
    r32 BDTR;           // 0x44: MOE 15
};
static_assert(sizeof(AdvTim) == 0x48, "TIM1 layout");

struct Usart {          // USART2 0x40004400, USART6 0x40011400
    r32 CR1;            // 0x00: UE 0, RE 2, TE 3, RXNEIE 5
    r32 CR2;            // 0x04
    r32 CR3;            // 0x08: DMAT 7
    r32 BRR;            // 0x0C
    r32 GTPR;           // 0x10
    r32 RTOR;           // 0x14
    r32 RQR;            // 0x18
    r32 ISR;            // 0x1C: ORE 3, RXNE 5, TC 6, TXE 7
    r32 ICR;            // 0x20: ORECF 3, TCCF 6
    r32 RDR;            // 0x24
    r32 TDR;            // 0x28
};
static_assert(sizeof(Usart) == 0x2C, "USART layout");

struct DmaStream {      // DMAx + 0x10 + 0x18 * stream
    r32 CR;             // EN 0, TCIE 4, DIR[7:6], MINC 10, CHSEL[27:25]
    r32 NDTR;
    r32 PAR;
    r32 M0AR;
    r32 M1AR;
    r32 FCR;
};

struct Dma {            // DMA1 0x40026000
    r32 LISR, HISR, LIFCR, HIFCR;  // stream 6 flags in HISR/HIFCR bits 16..21
    DmaStream S[8];
};
static_assert(sizeof(Dma) == 0x10 + 8 * 0x18, "DMA layout");

struct Iwdg {           // 0x40003000
    r32 KR, PR, RLR, SR, WINR;
};

struct Dwt {            // 0xE0001000
    r32 CTRL;           // 0x00: CYCCNTENA 0
    r32 CYCCNT;         // 0x04
};

inline Rcc* const RCC = reinterpret_cast<Rcc*>(0x40023800u);
inline Pwr* const PWR = reinterpret_cast<Pwr*>(0x40007000u);
inline Flash* const FLASH = reinterpret_cast<Flash*>(0x40023C00u);
inline Gpio* gpio(char port) { return reinterpret_cast<Gpio*>(0x40020000u + 0x400u * uint32_t(port - 'A')); }
inline Tim* const TIM2 = reinterpret_cast<Tim*>(0x40000000u);
inline Tim* const TIM3 = reinterpret_cast<Tim*>(0x40000400u);
inline Tim* const TIM5 = reinterpret_cast<Tim*>(0x40000C00u);
inline Tim* const TIM6 = reinterpret_cast<Tim*>(0x40001000u);
inline Tim* const TIM4 = reinterpret_cast<Tim*>(0x40000800u);
inline AdvTim* const TIM1 = reinterpret_cast<AdvTim*>(0x40010000u);
inline Usart* const USART2 = reinterpret_cast<Usart*>(0x40004400u);
inline Usart* const USART6 = reinterpret_cast<Usart*>(0x40011400u);
inline Dma* const DMA1 = reinterpret_cast<Dma*>(0x40026000u);
inline Iwdg* const IWDG = reinterpret_cast<Iwdg*>(0x40003000u);
inline Dwt* const DWT = reinterpret_cast<Dwt*>(0xE0001000u);
inline r32* const DWT_LAR = reinterpret_cast<r32*>(0xE0001FB0u);   // Cortex-M7 lock access
inline r32* const DEMCR = reinterpret_cast<r32*>(0xE000EDFCu);     // TRCENA bit 24
inline r32* const SCB_CPACR = reinterpret_cast<r32*>(0xE000ED88u); // CP10/CP11 full access
inline r32* const NVIC_ISER = reinterpret_cast<r32*>(0xE000E100u);

// RCC enable bits used
constexpr uint32_t AHB1_GPIOA = 1u << 0, AHB1_GPIOB = 1u << 1, AHB1_GPIOC = 1u << 2,
                   AHB1_GPIOD = 1u << 3, AHB1_GPIOE = 1u << 4, AHB1_GPIOH = 1u << 7, AHB1_DMA1 = 1u << 21;
constexpr uint32_t APB1_TIM2 = 1u << 0, APB1_TIM3 = 1u << 1, APB1_TIM5 = 1u << 3,
                   APB1_TIM4 = 1u << 2, APB1_TIM6 = 1u << 4, APB1_USART2 = 1u << 17,
                   APB1_PWR = 1u << 28;
constexpr uint32_t APB2_TIM1 = 1u << 0, APB2_USART6 = 1u << 5;

inline void nvic_enable(int irq) { NVIC_ISER[irq >> 5] = 1u << (irq & 31); }

}  // namespace reg
