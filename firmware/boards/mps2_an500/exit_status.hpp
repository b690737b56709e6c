// Exit statuses of the mps2-an500 tick runner (QEMU's process exit status through
// semihosting SYS_EXIT_EXTENDED). host/rfv/firmware/emulate.py turns each into a message.
#pragma once

#include <cstdint>

namespace rfv::mps2 {

enum ExitStatus : std::uint32_t {
    kExitOk = 0,             // every tick record was run
    kExitBadMagic = 10,      // no tick file at 0x60000000 (or not one)
    kExitBadVersion = 11,    // a tick-file version this image does not read
    kExitBadFile = 12,       // truncated or malformed tick file
    kExitBadConfig = 13,     // the core rejected the configuration in the tick file
    kExitMainReturned = 20,  // main() returned (never expected)
    kExitFault = 30,         // HardFault / MemManage / BusFault / UsageFault / NMI (+0..4)
};

}  // namespace rfv::mps2
