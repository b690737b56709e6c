"""ctypes binding of the simulated board XBee of the hosted board layer
(firmware/boards/hosted/air_module.h): the structs field by field and the functions' signatures.
rfv.sil.air.BoardModule is the Python face of the model (it fills rfv_air_config from a radio
profile); rfv.sil.board runs it inside the core's periods (rfv_board_periods_air)."""

from __future__ import annotations

import ctypes

import numpy as np

from rfv.firmware.core import load_library

MAX_RF = 128  # RFV_AIR_MAX_RF
MAX_UNITS = 16  # RFV_AIR_MAX_UNITS
ADVANCE_MAX = 512  # RFV_AIR_ADVANCE_MAX
STATUS_KINDS = ("ok", "failed", "too_large")  # RFV_AIR_STATUS_*
STOP_DRAWS = 6  # RFV_RUN_STOP_DRAWS

P = ctypes.c_void_p


class AirConfig(ctypes.Structure):
    _fields_ = [("air_time", P), ("air_bytes", P), ("status_frames", P), ("status_lens", P),
                ("loss_windows", P), ("n_loss_windows", ctypes.c_size_t), ("uart_bytes_per_period", ctypes.c_double),
                ("max_rf_payload", ctypes.c_uint32), ("serial_buffer", ctypes.c_uint32),
                ("cts_margin", ctypes.c_uint32), ("cts_reassert_free", ctypes.c_uint32),
                ("max_frame_data", ctypes.c_uint32), ("n_units", ctypes.c_uint32),
                ("status_stride", ctypes.c_uint32), ("mac_retries", ctypes.c_uint32),
                ("status_codes", ctypes.c_uint8 * 3), ("api", ctypes.c_uint8), ("escaped", ctypes.c_uint8),
                ("acks", ctypes.c_uint8), ("tx_request", ctypes.c_uint8), ("tx_rf_offset", ctypes.c_uint8),
                ("tx_options_offset", ctypes.c_uint8), ("tx_option_disable_ack", ctypes.c_uint8),
                ("start_byte", ctypes.c_uint8), ("escape_byte", ctypes.c_uint8), ("reserved", ctypes.c_uint8 * 2)]


class AirState(ctypes.Structure):
    _fields_ = [("free_at", ctypes.c_double), ("busy_s", ctypes.c_double), ("next_end", ctypes.c_double),
                ("bytes_in", ctypes.c_uint64), ("bytes_dropped", ctypes.c_uint64), ("frames_broken", ctypes.c_uint64),
                ("packets", ctypes.c_uint64), ("rf_bytes", ctypes.c_uint64), ("air_bytes", ctypes.c_uint64),
                ("status_failed", ctypes.c_uint64), ("too_large", ctypes.c_uint64),
                ("buf_n", ctypes.c_uint32), ("ready_bytes", ctypes.c_uint32), ("ready_n", ctypes.c_uint32),
                ("flight_n", ctypes.c_uint32), ("status_n", ctypes.c_uint32), ("draws", ctypes.c_uint32),
                ("cts", ctypes.c_uint8), ("draw_missing", ctypes.c_uint8), ("reserved", ctypes.c_uint8 * 6)]


class BoardAirRun(ctypes.Structure):
    _fields_ = [("radio_credit", ctypes.c_double), ("radio_bytes_per_period", ctypes.c_double),
                ("t_end", P), ("packets", P), ("packets_max", ctypes.c_size_t), ("n_packets", ctypes.c_size_t),
                ("cts_waits", ctypes.c_uint64), ("ins_baud", ctypes.c_uint32), ("honour_cts", ctypes.c_uint8),
                ("fault_clear", ctypes.c_uint8), ("stop", ctypes.c_uint8), ("reserved", ctypes.c_uint8)]


#: rfv_air_packet as a numpy record
PACKET_DTYPE = np.dtype([("start", "<f8"), ("end", "<f8"), ("air_bytes", "<u4"), ("len", "<u2"),
                         ("frame_id", "u1"), ("status", "u1"), ("rf", "u1", (MAX_RF,))])


def library() -> ctypes.CDLL:
    """The host library with the rfv_air_* signatures set."""
    lib = load_library()
    if getattr(lib, "_rfv_air_bound", False):
        return lib
    u8p = ctypes.c_char_p
    sigs = {
        "rfv_air_create": (P, [ctypes.POINTER(AirConfig)]),
        "rfv_air_destroy": (None, [P]),
        "rfv_air_feed_draws": (None, [P, u8p, ctypes.c_size_t]),
        "rfv_air_room": (ctypes.c_int64, [P]),
        "rfv_air_accept": (None, [P, u8p, ctypes.c_size_t, ctypes.c_double]),
        "rfv_air_packetise": (None, [P, ctypes.c_double, ctypes.c_int]),
        "rfv_air_advance": (ctypes.c_size_t, [P, ctypes.c_double, P, ctypes.c_size_t]),
        "rfv_air_take_statuses": (ctypes.c_size_t, [P, P, ctypes.c_size_t]),
        "rfv_air_get_state": (None, [P, ctypes.POINTER(AirState)]),
        "rfv_board_periods_air": (ctypes.c_size_t, [P, P, P, ctypes.c_size_t, ctypes.POINTER(BoardAirRun)]),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    # the sizes the library asserts (air_module.cpp static_asserts)
    assert ctypes.sizeof(AirConfig) == 104 and PACKET_DTYPE.itemsize == 152
    assert ctypes.sizeof(AirState) == 120 and ctypes.sizeof(BoardAirRun) == 64
    lib._rfv_air_bound = True
    return lib
