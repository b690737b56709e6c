#include "esc_pwm.hpp"

#include "pins.hpp"
#include "regs.hpp"

namespace board {

namespace {
uint32_t clamp_us(uint16_t v) { return v < 1000u ? 1000u : (v > 2000u ? 2000u : v); }

void pin_af(const Pin& p) {
    reg::Gpio* g = reg::gpio(p.port);
    g->MODER = (g->MODER & ~(3u << (2 * p.num))) | (2u << (2 * p.num));
    g->AFR[p.num / 8] = (g->AFR[p.num / 8] & ~(0xFu << (4 * (p.num % 8)))) | (uint32_t(p.af) << (4 * (p.num % 8)));
}
}  // namespace

void esc_init() {
    using namespace reg;
    RCC->AHB1ENR |= AHB1_GPIOE;
    RCC->APB2ENR |= APB2_TIM1;
    (void)RCC->APB2ENR;
    TIM1->CR1 = 0;
    TIM1->PSC = kApb2TimerHz / 1000000u - 1u;  // 1 MHz count
    TIM1->ARR = kEscFrameUs - 1u;              // 400 Hz frame
    // PWM mode 1 (OCxM = 110: active while CNT < CCRx) with preload (OCxPE), RM0410 Sec. 23.4.7-8
    TIM1->CCMR1 = (6u << 4) | (1u << 3) | (6u << 12) | (1u << 11);
    TIM1->CCMR2 = (6u << 4) | (1u << 3) | (6u << 12) | (1u << 11);
    TIM1->CCR1 = TIM1->CCR2 = TIM1->CCR3 = TIM1->CCR4 = 1000u;  // zero throttle from the first frame
    TIM1->CCER = (1u << 0) | (1u << 4) | (1u << 8) | (1u << 12);  // CC1E..CC4E, active high
    TIM1->CR1 = 1u << 7;                       // ARPE
    TIM1->EGR = 1u;                            // UG: load PSC, ARR and the CCR preloads
    TIM1->SR = 0;
    TIM1->BDTR = 1u << 15;                     // MOE (RM0410 Sec. 23.4.18): outputs on
    for (const Pin& p : kEsc) pin_af(p);       // pins switch to TIM1 only once it drives 1000 us
    TIM1->CR1 |= 1u;                           // CEN
}

void esc_write(const uint16_t pulse_us[4]) {
    reg::TIM1->CCR1 = clamp_us(pulse_us[0]);
    reg::TIM1->CCR2 = clamp_us(pulse_us[1]);
    reg::TIM1->CCR3 = clamp_us(pulse_us[2]);
    reg::TIM1->CCR4 = clamp_us(pulse_us[3]);
}

}  // namespace board
