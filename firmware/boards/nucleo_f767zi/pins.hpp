// NUCLEO-F767ZI (STM32F767ZIT6, LQFP144): every pin and peripheral the firmware uses, in one place.
// Facts from RM0410 (reference manual), the STM32F767ZI datasheet (alternate functions) and
// UM1974 (NUCLEO-144 user manual).
//
// | function            | peripheral            | pins (AF)                 | notes                                   |
// |---------------------|-----------------------|---------------------------|-----------------------------------------|
// | wheel 1 encoder A/B | TIM2 CH1/CH2, encoder | PA15 / PB3 (AF1)          | 32-bit CNT, x4 (SMS = 011)              |
// | wheel 2 encoder A/B | TIM5 CH1/CH2, encoder | PA0 / PA1 (AF2)           | 32-bit CNT; PA1 is RMII_REF_CLK on the  |
// |                     |                       |                           | NUCLEO: open SB13 (UM1974) to free it   |
// | wheel 1 edge time  | TIM3 CH1/CH2, XOR     | PB4 / PB5 (AF2)           | jumper: PA15 -> PB4, PB3 -> PB5;        |
// |                     | input capture         |                           | TI1 = A xor B (CR2.TI1S), both edges:   |
// |                     |                       |                           | the time of every count change          |
// | wheel 2 edge time   | TIM4 CH1/CH2, XOR     | PD12 / PD13 (AF2)         | jumper: PA0 -> PD12, PA1 -> PD13        |
// | VN-100 UART         | USART6                | PC6 TX / PC7 RX (AF8)     | 921600 8N1, RX interrupt -> ring buffer |
// | XBee UART           | USART2                | PD5 TX / PD6 RX (AF7)     | 230400 8N1, TX by DMA1 Stream6 Ch4,     |
// |                     |                       |                           | RX interrupt                            |
// | XBee CTS            | USART2_CTS            | PD3 (AF7), pull-up        | from XBee DIO7/CTS (pin 12, D7=1):      |
// |                     |                       |                           | CR3.CTSE, the TX holds while it is high |
// | 2 ms timebase       | TIM6 update interrupt | -                         | 1 MHz count, ARR 1999                   |
// | status LED          | GPIO                  | PB7 (LD2, blue)           | 1 Hz blink; fast blink: INS fault       |
// | fault LED           | GPIO                  | PB14 (LD3, red)           | on while ins_fault                      |
// | watchdog            | IWDG                  | -                         | 32 kHz LSI / 32, reload 100 -> ~100 ms  |
// | CPU load            | DWT CYCCNT            | -                         | cycles per tick / cycles per period     |
// | clock               | HSE bypass 8 MHz MCO  | PH0 (from the ST-LINK)    | PLL M4 N216 P2 Q9 -> 216 MHz, 48 MHz    |
//
// Edge timing: each encoder signal goes to two pins, the encoder timer's (counting) and the capture
// timer's. With TI1S = 1 the capture timer's TI1 is CH1 xor CH2 (xor CH3, left unconnected), which
// toggles at every quadrature transition, i.e. at every count change; CC1 captures both edges.
// The CH3 pins of TIM3 (PB0, PC8) and TIM4 (PB8, PD14) are never put in AF2, so CH3 adds 0 to the
// xor (hence the status LED is LD2 on PB7, not LD1 on PB0).
// At the tick the board reads the capture (CCR1), the encoder CNT and the capture again: if no
// new edge came in between, CNT is the counter value right after the captured edge.
//
// Timer clocks (RCC_DCKCFGR1.TIMPRE = 0): APB1 = 54 MHz, APB1 timers 108 MHz (TIM2/3/4/5/6);
// APB2 = 108 MHz (USART6). Capture timers count at 108 MHz / 8 = 13.5 MHz (74 ns), 16-bit wrap
// every 4.85 ms > one 2 ms period, so the age of an edge captured within the last period is
// unambiguous.
#pragma once

#include <cstdint>

namespace board {

constexpr uint32_t kSysClkHz = 216000000;
constexpr uint32_t kApb1Hz = 54000000;
constexpr uint32_t kApb2Hz = 108000000;
constexpr uint32_t kApb1TimerHz = 108000000;
constexpr uint32_t kCapturePrescaler = 8;
constexpr uint32_t kCaptureHz = kApb1TimerHz / kCapturePrescaler;  // 13.5 MHz

struct Pin {
    char port;     // 'A'..'H'
    uint8_t num;   // 0..15
    uint8_t af;    // alternate function number (0 for plain GPIO)
};

constexpr Pin kEnc1A{'A', 15, 1}, kEnc1B{'B', 3, 1};  // TIM2
constexpr Pin kEnc2A{'A', 0, 2}, kEnc2B{'A', 1, 2};   // TIM5
constexpr Pin kCap1A{'B', 4, 2}, kCap1B{'B', 5, 2};   // TIM3 CH1/CH2 (wired to wheel 1 A/B)
constexpr Pin kCap2A{'D', 12, 2}, kCap2B{'D', 13, 2}; // TIM4 CH1/CH2 (wired to wheel 2 A/B)
constexpr Pin kInsTx{'C', 6, 8}, kInsRx{'C', 7, 8};   // USART6
constexpr Pin kRadioTx{'D', 5, 7}, kRadioRx{'D', 6, 7};  // USART2
// USART2_CTS (datasheet alternate-function table: PD3 AF7). Pulled up, so an XBee that is
// missing or has D7 != 1 reads as "not ready": the firmware's TX queue backs up and counts its
// drops instead of bytes vanishing in a module that cannot take them.
constexpr Pin kRadioCts{'D', 3, 7};
constexpr Pin kLedStatus{'B', 7, 0};                  // LD2 (PB0/LD1 is TIM3_CH3: kept off AF2)
constexpr Pin kLedFault{'B', 14, 0};                  // LD3

// DMA: USART2_TX is DMA1 Stream 6, Channel 4 (RM0410 DMA1 request mapping).
constexpr uint32_t kRadioTxDmaStream = 6;
constexpr uint32_t kRadioTxDmaChannel = 4;

// NVIC interrupt numbers (RM0410 vector table).
constexpr int kIrqUsart2 = 38;
constexpr int kIrqUsart6 = 71;
constexpr int kIrqTim6Dac = 54;
constexpr int kIrqDma1Stream6 = 17;

}  // namespace board
