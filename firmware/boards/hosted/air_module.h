/* Hosted board layer: the simulated board's XBee module (serial receive buffer with CTS,
 * packetiser, radio channel, 0x8B transmit statuses), the model rfv.sil.air.BoardModule documents
 * and binds. It is the one implementation of that model: the simulated board calls it period by
 * period (rfv_air_room / rfv_air_accept / rfv_air_advance through ctypes) and rfv_board_periods_air
 * runs it between the core's periods inside one C call, so both paths give the same bytes.
 *
 * Everything that is a number of the radio (air time of each packet size, the serial buffer's
 * size and CTS thresholds, the status codes, the 0x8B frames) comes from the caller
 * (rfv.sil.air builds rfv_air_config from its profile); the CSMA-CA backoff draws come from the
 * caller's seeded generator through rfv_air_feed_draws. Board time is in seconds. Not part of the
 * MCU build. */
#ifndef RFV_AIR_MODULE_H
#define RFV_AIR_MODULE_H

#include "board_period.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RFV_AIR_MAX_RF 128   /* RF data bytes one packet may carry (profile NP <= this) */
#define RFV_AIR_MAX_UNITS 16 /* backoff draws take values 0 .. n_units - 1 */

enum { RFV_AIR_STATUS_OK = 0, RFV_AIR_STATUS_FAILED = 1, RFV_AIR_STATUS_TOO_LARGE = 2, RFV_AIR_STATUS_KINDS = 3 };

typedef struct rfv_air_config {
    /* channel time [s] of one packet: air_time[(ack * n_units + units) * (max_rf_payload + 1) + rf_len] */
    const double* air_time;
    /* bytes radiated for one packet: air_bytes[ack * (max_rf_payload + 1) + rf_len] */
    const uint32_t* air_bytes;
    /* the 0x8B frame for (kind, frame id): status_frames[(kind * 256 + fid) * status_stride], length
     * status_lens[kind * 256 + fid] */
    const uint8_t* status_frames;
    const uint8_t* status_lens;
    const double* loss_windows; /* n_loss_windows pairs [a, b) of board time [s]: an acknowledged packet started in one fails */
    size_t n_loss_windows;
    double uart_bytes_per_period; /* the board UART's capacity [bytes per period]: less arriving = the UART idled */
    uint32_t max_rf_payload;      /* NP [bytes] */
    uint32_t serial_buffer;       /* serial receive buffer [bytes] */
    uint32_t cts_margin;          /* CTS de-asserted this many bytes from full */
    uint32_t cts_reassert_free;   /* CTS asserted again with this many bytes free */
    uint32_t max_frame_data;      /* API frame data longer than this is a broken frame */
    uint32_t n_units;             /* backoff values 0 .. n_units - 1; 1: no backoff (no draws taken) */
    uint32_t status_stride;
    uint32_t mac_retries;         /* a failed acknowledged packet is sent 1 + mac_retries times */
    uint8_t status_codes[RFV_AIR_STATUS_KINDS]; /* delivery status byte of each kind */
    uint8_t api;                  /* 1: 0x10 transmit requests are packets; 0: transparent packetiser */
    uint8_t escaped;              /* API mode 2 */
    uint8_t acks;                 /* acknowledged unicast */
    uint8_t tx_request;           /* frame type of a transmit request (0x10) */
    uint8_t tx_rf_offset;         /* RF data offset in its frame data (14) */
    uint8_t tx_options_offset;    /* transmit options offset (13) */
    uint8_t tx_option_disable_ack;
    uint8_t start_byte;           /* 0x7E */
    uint8_t escape_byte;          /* 0x7D */
    uint8_t reserved[2];
} rfv_air_config;

/* A packet whose air time ended (delivered, or failed inside a loss window). */
typedef struct rfv_air_packet {
    double start;       /* board time the radio started it [s] */
    double end;         /* board time its air time ended [s] */
    uint32_t air_bytes; /* bytes radiated */
    uint16_t len;       /* RF data bytes */
    uint8_t frame_id;
    uint8_t status;     /* delivery status byte */
    uint8_t rf[RFV_AIR_MAX_RF];
} rfv_air_packet;

typedef struct rfv_air_state {
    double free_at;     /* board time the channel is free [s] */
    double busy_s;      /* channel time used so far [s] */
    double next_end;    /* end of the first packet on the air [s] (or -1) */
    uint64_t bytes_in, bytes_dropped, frames_broken, packets, rf_bytes, air_bytes, status_failed, too_large;
    uint32_t buf_n;     /* bytes in the buffer not yet cut into packets */
    uint32_t ready_bytes; /* serial bytes the packets waiting for the channel still hold */
    uint32_t ready_n, flight_n;
    uint32_t status_n;  /* bytes of 0x8B frames waiting for the board's UART */
    uint32_t draws;     /* backoff draws left */
    uint8_t cts;
    uint8_t draw_missing; /* 1: a packet started with no backoff draw fed (a caller's error; 0 used) */
    uint8_t reserved[6];
} rfv_air_state;

typedef struct rfv_air rfv_air;

RFV_API rfv_air* rfv_air_create(const rfv_air_config* cfg); /* NULL: bad configuration */
RFV_API void rfv_air_destroy(rfv_air* m);
/* Backoff values (each < n_units) appended to the ones the module takes, one per packet started. */
RFV_API void rfv_air_feed_draws(rfv_air* m, const uint8_t* units, size_t n);
/* Bytes the board may send before CTS is de-asserted (0 while it is); updates CTS. */
RFV_API int64_t rfv_air_room(rfv_air* m);
/* Bytes that arrived on DIN in the period ending at board time t (those beyond the buffer are dropped). */
RFV_API void rfv_air_accept(rfv_air* m, const uint8_t* data, size_t len, double t);
/* Cut the buffer into packets at board time t (idle: the UART went quiet, the rest is a packet too). */
RFV_API void rfv_air_packetise(rfv_air* m, double t, int idle);
/* Runs the channel up to board time t; writes the packets whose air time ended (at most max, in
 * order) and returns their number. A call returns all of them if max >= RFV_AIR_ADVANCE_MAX. */
#define RFV_AIR_ADVANCE_MAX 512
RFV_API size_t rfv_air_advance(rfv_air* m, double t, rfv_air_packet* out, size_t max);
/* 0x8B frames for the board's UART since the last call (at most max bytes; the rest stays). */
RFV_API size_t rfv_air_take_statuses(rfv_air* m, uint8_t* out, size_t max);
RFV_API void rfv_air_get_state(const rfv_air* m, rfv_air_state* out);

/* rfv_board_periods with the board XBee in the loop: per period k, exactly what the simulated
 * board's step() does around rfv_board_period:
 *
 *   the module's 0x8B frames so far go to the core's radio RX (radio_in, before the tick)
 *   credit += bytes_per_period; take = (whole part of credit)
 *   if honour_cts: room = rfv_air_room(); if room < take: take = room, cts_waits += 1
 *   radio_n = the core's take (at most take); credit -= radio_n
 *   if radio_n < take: credit -= (whole part of credit)            (the UART idled)
 *   rfv_air_accept(radio bytes, t_end[k]); rfv_air_advance(t_end[k]) -> packets
 *
 * It stops after a period that produced bytes for the VN-100, changed its UART's baud or asked
 * for the fault record to be erased (as rfv_board_periods), and before a period when fewer than
 * (packets the module holds + take + 1) backoff draws or packet slots are left (RFV_RUN_STOP_DRAWS:
 * the caller feeds draws or takes the packets, and calls again). io[k].radio_in must be NULL (no
 * host bytes in such a run); the call sets and clears it. io[k].radio_out must hold
 * serial_buffer + bytes_per_period + 2 bytes. */
enum { RFV_RUN_STOP_DRAWS = 6 };

typedef struct rfv_board_air_run {
    double radio_credit;           /* in/out [bytes] */
    double radio_bytes_per_period; /* radio_baud / 10 * period */
    const double* t_end;           /* board time at the end of each period [s] */
    rfv_air_packet* packets;       /* out: packets whose air time ended, in order */
    size_t packets_max;
    size_t n_packets;              /* out */
    uint64_t cts_waits;            /* out: periods in which CTS held the UART back */
    uint32_t ins_baud;             /* in: the VN-100 UART baud before; out: after the last period */
    uint8_t honour_cts;            /* in */
    uint8_t fault_clear;           /* out */
    uint8_t stop;                  /* out: RFV_RUN_STOP_* */
    uint8_t reserved;
} rfv_board_air_run;

RFV_API size_t rfv_board_periods_air(rfv_core* core, rfv_air* air, rfv_board_period_io* io, size_t n,
                                     rfv_board_air_run* run);

#ifdef __cplusplus
}
#endif

#endif
