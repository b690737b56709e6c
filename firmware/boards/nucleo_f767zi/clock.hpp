#pragma once
namespace board {
// Switches SYSCLK to 216 MHz (see clock.cpp); call first in main().
// 216 MHz from the HSE (true) or, when the HSE is not ready within its time-out, from the HSI
// (false; UART baud rates then carry the HSI's trimming error, up to 1 %).
bool clock_init();
}  // namespace board
