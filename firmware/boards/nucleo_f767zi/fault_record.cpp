// Fault handlers and the reset cause (ARMv7-M ARM B1.5.6 exception entry and stacking, B3.2.15
// CFSR, B3.2.16 HFSR, B3.2.17 MMFAR, B3.2.18 BFAR, B3.2.6 AIRCR; RM0410 RCC_CSR in the RCC
// chapter). A HardFault, MemManage, BusFault, UsageFault or NMI stores the fault status
// registers and the stacked PC and LR in a no-init record and requests a system reset
// (SYSRESETREQ), so the board reboots at once and reports what happened instead of spinning
// until the watchdog bites with nothing said.
#include "fault_record.hpp"

#include "rfv_protocol.hpp"

namespace {

constexpr uint32_t kFaultMagic = 0x46524543u;  // "CERF"

volatile uint32_t* const SCB_CFSR = reinterpret_cast<volatile uint32_t*>(0xE000ED28u);
volatile uint32_t* const SCB_HFSR = reinterpret_cast<volatile uint32_t*>(0xE000ED2Cu);
volatile uint32_t* const SCB_MMFAR = reinterpret_cast<volatile uint32_t*>(0xE000ED34u);
volatile uint32_t* const SCB_BFAR = reinterpret_cast<volatile uint32_t*>(0xE000ED38u);
volatile uint32_t* const SCB_AIRCR = reinterpret_cast<volatile uint32_t*>(0xE000ED0Cu);
volatile uint32_t* const RCC_CSR = reinterpret_cast<volatile uint32_t*>(0x40023874u);

__attribute__((section(".noinit"))) board::FaultRecord g_fault;

uint32_t checksum(const board::FaultRecord& r) {
    return r.magic ^ r.kind ^ r.cfsr ^ r.hfsr ^ r.addr ^ r.pc ^ r.lr;
}

}  // namespace

// Called by the handlers with the stacked exception frame (r0, r1, r2, r3, r12, lr, pc, xpsr).
extern "C" __attribute__((used, noreturn)) void rfv_fault_record(const uint32_t* frame, uint32_t kind) {
    const uint32_t cfsr = *SCB_CFSR;
    uint32_t addr = 0;
    if (cfsr & (1u << 15)) addr = *SCB_BFAR;        // BFARVALID
    else if (cfsr & (1u << 7)) addr = *SCB_MMFAR;   // MMARVALID
    g_fault.kind = kind;
    g_fault.cfsr = cfsr;
    g_fault.hfsr = *SCB_HFSR;
    g_fault.addr = addr;
    g_fault.pc = frame ? frame[6] : 0;
    g_fault.lr = frame ? frame[5] : 0;
    g_fault.magic = kFaultMagic;
    g_fault.check = checksum(g_fault);
    __asm volatile("dsb" ::: "memory");
    *SCB_AIRCR = (0x05FAu << 16) | (1u << 2);  // VECTKEY, SYSRESETREQ
    __asm volatile("dsb" ::: "memory");
    for (;;) {
    }
}

// The handlers: EXC_RETURN bit 2 says which stack holds the frame (0: MSP, 1: PSP).
#define RFV_FAULT_HANDLER(name, kind)                         \
    extern "C" __attribute__((naked)) void name() {           \
        __asm volatile(                                       \
            "tst lr, #4\n"                                    \
            "ite eq\n"                                        \
            "mrseq r0, msp\n"                                 \
            "mrsne r0, psp\n"                                 \
            "movs r1, %0\n"                                   \
            "b rfv_fault_record\n" ::"i"(kind));              \
    }

RFV_FAULT_HANDLER(HardFault_Handler, 1)
RFV_FAULT_HANDLER(MemManage_Handler, 2)
RFV_FAULT_HANDLER(BusFault_Handler, 3)
RFV_FAULT_HANDLER(UsageFault_Handler, 4)
RFV_FAULT_HANDLER(NMI_Handler, 5)

namespace board {

void read_reset_cause(rfv_board_health& h) {
    namespace R = rfv::proto::ResetFlags;
    const uint32_t csr = *RCC_CSR;
    uint8_t f = 0;
    if (csr & (1u << 25)) f |= R::brown_out;  // BORRSTF
    if (csr & (1u << 26)) f |= R::pin;        // PINRSTF
    if (csr & (1u << 27)) f |= R::power_on;   // PORRSTF
    if (csr & (1u << 28)) f |= R::software;   // SFTRSTF
    if (csr & (1u << 29)) f |= R::iwdg;       // IWDGRSTF
    if (csr & (1u << 30)) f |= R::wwdg;       // WWDGRSTF
    if (csr & (1u << 31)) f |= R::low_power;  // LPWRRSTF
    *RCC_CSR = csr | (1u << 24);              // RMVF: clear the flags for the next boot
    h.reset_flags = f;
    // A power-on reset leaves the SRAM undefined: the record counts only after other resets.
    const bool valid = g_fault.magic == kFaultMagic && g_fault.check == checksum(g_fault) &&
                       !(f & (R::power_on | R::brown_out));
    if (valid) {
        h.fault_kind = uint8_t(g_fault.kind);
        h.fault_cfsr = g_fault.cfsr;
        h.fault_hfsr = g_fault.hfsr;
        h.fault_addr = g_fault.addr;
        h.fault_pc = g_fault.pc;
        h.fault_lr = g_fault.lr;
    } else if (f & R::iwdg) {
        h.fault_kind = uint8_t(rfv::proto::FaultKind::WATCHDOG);
    }
    g_fault.magic = 0;
}

void clear_fault_record(rfv_board_health& h) {
    h.fault_kind = 0;
    h.fault_cfsr = h.fault_hfsr = h.fault_addr = h.fault_pc = h.fault_lr = 0;
    g_fault.magic = 0;
}

}  // namespace board
