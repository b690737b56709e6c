#include "cmsdk_uart.hpp"

namespace rfv::mps2 {
namespace {
constexpr std::uintptr_t kData = 0x00;
constexpr std::uintptr_t kState = 0x04;
constexpr std::uintptr_t kCtrl = 0x08;
constexpr std::uintptr_t kBaudDiv = 0x10;
constexpr std::uint32_t kStateTxFull = 1u << 0;
constexpr std::uint32_t kStateRxFull = 1u << 1;
constexpr std::uint32_t kCtrlTxEnable = 1u << 0;
constexpr std::uint32_t kCtrlRxEnable = 1u << 1;
}  // namespace

void CmsdkUart::init(std::uint32_t bauddiv) const {
    reg(kBaudDiv) = bauddiv < 16 ? 16 : bauddiv;
    reg(kCtrl) = kCtrlTxEnable | kCtrlRxEnable;
}

void CmsdkUart::put(std::uint8_t byte) const {
    while (reg(kState) & kStateTxFull) {
    }
    reg(kData) = byte;
}

void CmsdkUart::write(const std::uint8_t* data, std::size_t n) const {
    for (std::size_t i = 0; i < n; ++i) put(data[i]);
}

bool CmsdkUart::readable() const { return (reg(kState) & kStateRxFull) != 0; }

std::uint8_t CmsdkUart::get() const {
    while (!readable()) {
    }
    return static_cast<std::uint8_t>(reg(kData) & 0xFFu);
}

}  // namespace rfv::mps2
