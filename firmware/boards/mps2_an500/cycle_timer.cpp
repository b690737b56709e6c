#include "cycle_timer.hpp"

namespace rfv::mps2 {
namespace {
// CMSDK APB timer (ARM DDI 0479): CTRL 0x00 (bit 0 enable), VALUE 0x04, RELOAD 0x08.
volatile std::uint32_t& reg(std::uintptr_t offset) {
    return *reinterpret_cast<volatile std::uint32_t*>(0x40000000u + offset);
}
}  // namespace

void CycleTimer::start() {
    reg(0x00) = 0;
    reg(0x08) = 0xFFFFFFFFu;
    reg(0x04) = 0xFFFFFFFFu;
    reg(0x00) = 1u;  // enable, no interrupt, counts the peripheral clock
}

}  // namespace rfv::mps2
