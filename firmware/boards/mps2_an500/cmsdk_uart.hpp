// Polled driver for the ARM CMSDK APB UART (UART0 at 0x40004000 on mps2-an500).
//
// Registers (ARM CoreLink CMSDK, DDI 0479): DATA 0x00, STATE 0x04 (bit 0 TX buffer full,
// bit 1 RX buffer full), CTRL 0x08 (bit 0 TX enable, bit 1 RX enable), INTSTATUS 0x0C,
// BAUDDIV 0x10 (>= 16). QEMU drops bytes written while TX is disabled, so init() first.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rfv::mps2 {

constexpr std::uintptr_t kUart0Base = 0x40004000u;
constexpr std::uintptr_t kUart1Base = 0x40005000u;
constexpr std::uintptr_t kUart2Base = 0x40006000u;
constexpr std::uintptr_t kUart3Base = 0x40007000u;

class CmsdkUart {
public:
    explicit constexpr CmsdkUart(std::uintptr_t base) : base_(base) {}

    // Enables TX and RX; `bauddiv` = peripheral clock / baud (25 MHz / 230400 = 108).
    void init(std::uint32_t bauddiv) const;
    void put(std::uint8_t byte) const;
    void write(const std::uint8_t* data, std::size_t n) const;
    bool readable() const;
    std::uint8_t get() const;  // blocks until a byte is there

private:
    volatile std::uint32_t& reg(std::uintptr_t offset) const {
        return *reinterpret_cast<volatile std::uint32_t*>(base_ + offset);
    }
    std::uintptr_t base_;
};

}  // namespace rfv::mps2
