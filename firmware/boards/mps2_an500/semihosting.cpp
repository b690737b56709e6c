#include "semihosting.hpp"

namespace rfv::mps2 {
namespace {

constexpr std::uint32_t kSysExitExtended = 0x20;  // ARM semihosting v2 operation
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

std::uint32_t semihost_call(std::uint32_t op, const void* arg) {
    register std::uint32_t r0 __asm__("r0") = op;
    register const void* r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

}  // namespace

void semihost_exit(std::uint32_t status) {
    // SYS_EXIT_EXTENDED takes a two-word block: the reason and the exit status.
    const std::uint32_t block[2] = {kAdpStoppedApplicationExit, status};
    semihost_call(kSysExitExtended, block);
    for (;;) {
    }
}

}  // namespace rfv::mps2
