// The rules both many-period calls (rfv_board_periods, core_c_api.cpp; rfv_board_periods_air,
// air_module.cpp) apply after each period, as SimBoard.step does: one copy of each, so the two
// calls and the Python board cannot drift apart.
#ifndef RFV_HOSTED_PERIOD_RULES_HPP
#define RFV_HOSTED_PERIOD_RULES_HPP

#include <cstddef>
#include <cstdint>

#include "board_period.h"

namespace rfv_hosted {

// The radio UART's byte credit after a period that had `credit` bytes, offered the core `take`
// of them and got `got` back: a short take (the core had less to send) keeps only the fraction.
inline double credit_after(double credit, std::size_t got, int64_t take) {
    double c = credit - static_cast<double>(got);
    if (got < static_cast<std::size_t>(take)) c -= static_cast<double>(static_cast<int64_t>(c));
    return c;
}

// True (and the reason in run->stop, run->fault_clear, run->ins_baud) when the board must act
// before the next period: the period gave the VN-100 bytes, changed its UART's baud or asked to
// erase the fault record. `Run` is rfv_board_run or rfv_board_air_run.
template <class Run>
inline bool sensor_stop(rfv_core* core, const rfv_board_period_io& io, Run* run) {
    const uint32_t baud = rfv_core_ins_uart_baud(core);
    const int clear = rfv_core_take_fault_clear(core);
    if (io.ins_n == 0 && baud == run->ins_baud && !clear) return false;
    run->stop = clear ? RFV_RUN_STOP_FAULT_CLEAR
                      : (io.ins_n > 0 ? RFV_RUN_STOP_INS_TX : RFV_RUN_STOP_INS_BAUD);
    run->fault_clear = clear ? 1 : 0;
    run->ins_baud = baud;
    return true;
}

}  // namespace rfv_hosted

#endif
