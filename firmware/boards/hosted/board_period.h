/* Hosted board layer: one simulated-board period in ONE C call (for the simulated board, hil/,
 * whose 2 ms loop is otherwise four to six ctypes calls). It is a thin loop over the public C ABI
 * of core_c_api.h and makes exactly these calls, in this order, with these arguments:
 *
 * (fields of rfv_board_period_io below)
 *   for i in 0 .. n_chunks-1:  rfv_core_feed_ins(core, ins + start_i, ends[i] - start_i)
 *                              rfv_core_poll(core, poll_us[i])        (start_0 = 0, start_i = ends[i-1])
 *   if radio_len > 0:          rfv_core_feed_radio(core, radio_in, radio_len)
 *   rfv_core_tick(core, now_us, enc1_count, enc2_count, edges)        (edges may be NULL)
 *   ins_n = rfv_core_take_ins_tx(core, ins_out, ins_max)
 *   radio_n = radio_max > 0 ? rfv_core_take_radio_tx(core, radio_out, radio_max) : 0
 *
 * so a board using it is indistinguishable, byte for byte, from one making the calls itself
 * (tests/firmware/test_board_period.py). Not part of the MCU build. */
#ifndef RFV_BOARD_PERIOD_H
#define RFV_BOARD_PERIOD_H

#include "rfv/core_c_api.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The period's arguments and results in one struct (one pointer through the FFI instead of 16
 * arguments). Inputs: ins .. radio_max; outputs: ins_n, radio_n. */
typedef struct rfv_board_period_io {
    const uint8_t* ins;      /* the n_chunks VN-100 chunks, concatenated */
    const size_t* ends;      /* end offset of chunk i in ins */
    const uint64_t* poll_us; /* poll time after chunk i [us] */
    size_t n_chunks;
    const uint8_t* radio_in; /* bytes for the radio RX (radio_len may be 0) */
    size_t radio_len;
    uint64_t now_us;
    uint32_t enc1_count;
    uint32_t enc2_count;
    const rfv_edge_capture* edges; /* two captures, or NULL */
    uint8_t* ins_out;
    size_t ins_max;
    uint8_t* radio_out;
    size_t radio_max;
    size_t ins_n;   /* out: bytes taken for the VN-100 */
    size_t radio_n; /* out: bytes taken for the radio */
} rfv_board_period_io;

/* Returns io->radio_n. */
RFV_API size_t rfv_board_period(rfv_core* core, rfv_board_period_io* io);

/* Many periods in one call, for the simulated board's lockstep runs: rfv_board_period on io[0],
 * io[1], ... in order, each period's radio take sized by the radio UART's byte credit exactly as
 * the simulated board sizes it (rfv/sil/board.py, SimBoard.step):
 *
 *   credit += bytes_per_period; radio_max = (whole part of credit)
 *   radio_n = rfv_core_take_radio_tx(...radio_max); credit -= radio_n
 *   if radio_n < radio_max: credit -= (whole part of credit)   (the UART idled: capacity lost)
 *
 * It stops early where the board has to act before the next period can run:
 *   - after a period that produced bytes for the VN-100 (ins_n > 0: the sensor answers them),
 *     changed the VN-100 UART's baud, or asked for the fault record to be erased (the board's
 *     rfv_core_take_fault_clear is made here and reported in fault_clear);
 *   - with stop_after_radio, after a period whose radio take was not empty (radio_n > 0: a
 *     board XBee in API mode answers a transmit request with a status the core reads).
 * Fields of io[k] the call sets: radio_max, ins_n, radio_n; the caller sets the rest (radio_out
 * must hold the radio bytes of period k, at most the whole part of credit + bytes_per_period).
 * Returns the number of periods run. */
enum {
    RFV_RUN_STOP_NONE = 0,
    RFV_RUN_STOP_INS_TX = 1,
    RFV_RUN_STOP_INS_BAUD = 2,
    RFV_RUN_STOP_FAULT_CLEAR = 3,
    RFV_RUN_STOP_RADIO = 5 /* 4 is unused: flow control is the board XBee's (air_module.h) */
};

typedef struct rfv_board_run {
    double radio_credit;           /* in/out: the radio UART's byte credit [bytes] */
    double radio_bytes_per_period; /* radio_baud / 10 * period */
    uint32_t ins_baud;             /* in: the VN-100 UART baud before; out: after the last period */
    uint8_t fault_clear;           /* out: 1 if the last period run asked to erase the fault record */
    uint8_t stop;                  /* out: RFV_RUN_STOP_* */
    uint8_t stop_after_radio;      /* in: 1 = stop after a period with radio_n > 0 */
    uint8_t reserved;
} rfv_board_run;

RFV_API size_t rfv_board_periods(rfv_core* core, rfv_board_period_io* io, size_t n, rfv_board_run* run);

#ifdef __cplusplus
}
#endif

#endif
