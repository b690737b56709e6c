// VN-100 UART stream parser: binary output packets and ASCII reply lines, interleaved.
//
// Binary packet (VN-100 user manual, binary output protocol; output configured by
// vn100_config.hpp): 0xFA sync, group byte 0x01 (common group), u16 group field 0x0029 little-endian
// (TimeStartup | YawPitchRoll | AngularRate), payload little-endian: TimeStartup u64 [ns],
// yaw, pitch, roll 3 x f32 [deg], angular rate 3 x f32 [rad/s] in the sensor axes S, then CRC-16
// (CCITT polynomial 0x1021, init 0, no reflection) big-endian, over group..payload, so that the CRC
// over group..crc is 0. 38 bytes in all.
// ASCII line: '$' ... '*' XX "\r\n", XX the 8-bit XOR of the bytes between '$' and '*' in
// hex, or '$' ... '*' XXXX "\r\n", XXXX their CRC-16 (the same CRC as the binary packets; the
// VN-100 answers this way when its Communication Protocol Control register 30 asks for it).
//
// Resynchronisation: a packet whose CRC fails is counted and the parser restarts at the byte after
// its 0xFA, so a truncated packet followed by a good one costs one CRC error and the good one is
// still found. An ASCII line broken by a non-printable byte is dropped from that byte on.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rfv_frame.hpp"

namespace rfv {

// CRC-16 of the VN-100 binary protocol: the same CCITT polynomial 0x1021 (no reflection) as
// our frames, started from 0 instead of 0xFFFF: the protocol runtime's one CRC function.
inline uint16_t vn100_crc16(const uint8_t* data, size_t len) { return proto::crc16(data, len, 0); }
// 8-bit XOR checksum of the VN-100 ASCII protocol.
uint8_t vn100_xor8(const uint8_t* data, size_t len);

struct Vn100Sample {
    uint64_t time_startup_ns;  // VN-100 TimeStartup [ns]
    float ypr_deg[3];          // yaw, pitch, roll of S relative to NED [deg]
    float rate[3];             // angular rate in S [rad/s]
};

class Vn100Parser {
public:
    static constexpr uint8_t kSync = 0xFA;
    static constexpr uint8_t kGroup = 0x01;
    static constexpr uint16_t kFields = 0x0029;
    static constexpr size_t kPacketLen = 38;
    static constexpr size_t kMaxLine = 120;

    enum class Event { None, Sample, Line };

    void reset();
    // Appends one received byte. Call next() until it returns None after each push.
    void push(uint8_t b);
    // Appends the first bytes of data[0..len) up to the next byte at which the parser has a
    // decision to make (the end of a packet's header, the end of a packet; one byte of an ASCII
    // line or of garbage) and returns how many it took (at least one if len > 0). Call next()
    // until it returns None after each call: the events and counters are those of push() byte
    // by byte, while a 38-byte packet costs three calls instead of 38.
    size_t push_some(const uint8_t* data, size_t len);
    // Processes buffered bytes until an event or until more bytes are needed.
    Event next();

    const Vn100Sample& sample() const { return sample_; }
    // The last ASCII line between '$' and '*' (checksum verified), NUL-terminated.
    const char* line() const { return line_; }
    size_t line_len() const { return line_len_; }

    uint32_t packets() const { return packets_; }
    uint32_t crc_errors() const { return crc_errors_; }
    uint32_t bad_lines() const { return bad_lines_; }
    uint32_t discarded() const { return discarded_; }

private:
    void drop(size_t n);
    Event try_binary();
    Event try_line();

    uint8_t buf_[kMaxLine + 8] = {};
    size_t len_ = 0;
    Vn100Sample sample_{};
    char line_[kMaxLine + 1] = {};
    size_t line_len_ = 0;
    uint32_t packets_ = 0, crc_errors_ = 0, bad_lines_ = 0, discarded_ = 0;
};

}  // namespace rfv
