// NUCLEO-F767ZI (STM32F767ZIT6, LQFP144): every pin and peripheral the firmware uses, in one place.
// Facts from RM0410 (reference manual), the STM32F767ZI datasheet (alternate functions) and
// UM1974 (NUCLEO-144 user manual).
//
// | function            | peripheral            | pins (AF)                 | notes                                   |
// |---------------------|-----------------------|---------------------------|-----------------------------------------|
// | wheel 1 encoder A/B | TIM2 CH1/CH2, encoder | PA15 / PB3 (AF1)          | 32-bit CNT, x4 (SMS = 011)              |
// | wheel 2 encoder A/B | TIM5 CH1/CH2, encoder | PA0 / PA1 (AF2)           | 32-bit CNT; PA1 is RMII_REF_CLK on the  |
// |                     |                       |                           | NUCLEO: open SB13 (UM1974) to free it   |
// | edge timing       | EXTI 0, 1, 3, 15      | the encoder pins above    | both edges, priority 0: DWT stamp and   |
// |                     |                       |                           | CNT at every count change, no jumpers   |
// | VN-100 UART         | USART6                | PC6 TX / PC7 RX (AF8)     | 921600 8N1 (the boot searches 9600 ..   |
// |                     |                       |                           | 921600), RX interrupt -> ring buffer    |
// | XBee UART           | USART2                | PD5 TX / PD6 RX (AF7)     | 230400 8N1, TX by DMA1 Stream6 Ch4,     |
// |                     |                       |                           | RX interrupt                            |
// | XBee CTS            | USART2_CTS            | PD3 (AF7), pull-up        | from XBee DIO7/CTS (pin 12, D7=1):      |
// |                     |                       |                           | CR3.CTSE, the TX holds while it is high |
// | 2 ms timebase       | TIM6 update interrupt | -                         | 1 MHz count, ARR 1999                   |
// | status LED          | GPIO                  | PB7 (LD2, blue)           | 1 Hz blink; fast blink: INS fault       |
// | fault LED           | GPIO                  | PB14 (LD3, red)           | on while ins_fault                      |
// | watchdog            | IWDG                  | -                         | 32 kHz LSI / 32, reload 100 -> ~100 ms, |
// |                     |                       |                           | started first, frozen while halted      |
// | CPU load            | DWT CYCCNT            | -                         | cycles per tick / cycles per period     |
// | clock               | HSE bypass 8 MHz MCO  | PH0 (from the ST-LINK)    | PLL M4 N216 P2 Q9 -> 216 MHz, 48 MHz;   |
// |                     |                       |                           | HSE late: HSI 16 MHz, PLL M8 (flagged)  |
//
// Edge timing (edge_timing.cpp): the A/B pins also drive EXTI lines 15, 3 (wheel 1) and 0, 1
// (wheel 2), both edges; the handler stamps DWT CYCCNT and reads the encoder timer's CNT. No
// extra pins or jumpers. Internal pull-ups/-downs are off on the encoder pins: the E3 drives
// its outputs at 5 V (the pins are 5 V tolerant, FT).
//
// Timer clocks (RCC_DCKCFGR1.TIMPRE = 0): APB1 = 54 MHz, APB1 timers 108 MHz (TIM2/3/4/5/6);
// APB2 = 108 MHz (USART6).
#pragma once

#include <cstdint>

namespace board {

constexpr uint32_t kSysClkHz = 216000000;
constexpr uint32_t kApb1Hz = 54000000;
constexpr uint32_t kApb2Hz = 108000000;
constexpr uint32_t kApb1TimerHz = 108000000;
constexpr uint32_t kHsiHz = 16000000;  // fallback PLL source when the HSE does not start

struct Pin {
    char port;     // 'A'..'H'
    uint8_t num;   // 0..15
    uint8_t af;    // alternate function number (0 for plain GPIO)
};

constexpr Pin kEnc1A{'A', 15, 1}, kEnc1B{'B', 3, 1};  // TIM2
constexpr Pin kEnc2A{'A', 0, 2}, kEnc2B{'A', 1, 2};   // TIM5
constexpr Pin kInsTx{'C', 6, 8}, kInsRx{'C', 7, 8};   // USART6
constexpr Pin kRadioTx{'D', 5, 7}, kRadioRx{'D', 6, 7};  // USART2
// USART2_CTS (datasheet alternate-function table: PD3 AF7). Pulled up, so an XBee that is
// missing or has D7 != 1 reads as "not ready": the firmware's TX queue backs up and counts its
// drops instead of bytes vanishing in a module that cannot take them.
constexpr Pin kRadioCts{'D', 3, 7};
constexpr Pin kLedStatus{'B', 7, 0};                  // LD2 (blue)
constexpr Pin kLedFault{'B', 14, 0};                  // LD3

// DMA: USART2_TX is DMA1 Stream 6, Channel 4 (RM0410 DMA1 request mapping).
constexpr uint32_t kRadioTxDmaStream = 6;
constexpr uint32_t kRadioTxDmaChannel = 4;

// NVIC interrupt numbers (RM0410 vector table).
constexpr int kIrqUsart2 = 38;
constexpr int kIrqUsart6 = 71;
constexpr int kIrqTim6Dac = 54;
constexpr int kIrqDma1Stream6 = 17;
constexpr int kIrqExti0 = 6, kIrqExti1 = 7, kIrqExti3 = 9, kIrqExti15_10 = 40;

}  // namespace board
