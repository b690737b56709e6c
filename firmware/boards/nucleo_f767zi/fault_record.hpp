// Fault record and reset cause of the NUCLEO board: what ended the previous run survives the
// reset in no-init RAM and goes into the Health message (rfv_board_health).
#pragma once

#include <cstdint>

#include "rfv/core_c_api.h"

namespace board {

// The record kept across a reset (section .noinit: neither loaded nor zeroed at startup).
struct FaultRecord {
    uint32_t magic;  // kFaultMagic when the record is valid
    uint32_t kind;   // FaultKind
    uint32_t cfsr, hfsr, addr, pc, lr;
    uint32_t check;  // magic ^ kind ^ cfsr ^ hfsr ^ addr ^ pc ^ lr
};

// Reads RCC_CSR (then clears its flags with RMVF) and the fault record (then invalidates it, so
// a power cycle or the next clean reset does not report it again), into h. An IWDG reset
// without a record is reported as FaultKind WATCHDOG (the loop hung without a fault).
void read_reset_cause(rfv_board_health& h);

// Forgets the record already read (CLEAR_FAULT_RECORD: it is then not in Health any more).
void clear_fault_record(rfv_board_health& h);

}  // namespace board
