// RFV framing runtime (hand-written; the messages are in the generated rfv_protocol.hpp).
//
// Frame: sync 0xA5, len, msg_id, seq, payload[len], crc16 (little-endian) over
// len..payload. CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, xorout 0,
// check value 0x29B1. No heap, no exceptions, no hardware headers; C++17.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rfv_protocol.hpp"

namespace rfv {
namespace proto {

// CRC-16 with the CCITT polynomial 0x1021 (no reflection, no final xor) of data[0..len),
// continuing from `crc`: init 0xFFFF (the default) is CRC-16/CCITT-FALSE, our frames' CRC (check
// value 0x29B1); init 0 is CRC-16/XMODEM, the VN-100 binary protocol's (check value 0x31C3, used
// by the firmware's VN-100 parser). One function for both.
uint16_t crc16(const uint8_t* data, std::size_t len, uint16_t crc = 0xFFFF);

// Writes one complete frame into out[0..cap). Returns the frame length, or 0 (nothing
// written) if len > kMaxPayload or the frame does not fit in cap.
std::size_t write_frame(uint8_t msg_id, uint8_t seq, const uint8_t* payload, std::size_t len, uint8_t* out,
                        std::size_t cap);

// Fills in sync, header and CRC of a frame whose payload was already written at
// out + kHeaderSize; returns the frame length (kFrameOverhead + len).
std::size_t seal_frame(uint8_t msg_id, uint8_t seq, std::size_t len, uint8_t* out);

// Encodes msg (quantised, saturated, flagged: see rfv_protocol.hpp) as one frame into
// out[0..cap). Returns the frame length, or 0 if cap is too small.
template <class Msg>
std::size_t write_message(const Msg& msg, uint8_t seq, uint8_t* out, std::size_t cap,
                          bool* saturated = nullptr) {
    if (cap < Msg::kPayloadSize + kFrameOverhead) return 0;
    encode(msg, out + kHeaderSize, saturated);
    return seal_frame(Msg::kId, seq, Msg::kPayloadSize, out);
}

// A received frame; payload points into the parser's buffer (valid until the next push/next).
struct FrameView {
    uint8_t msg_id = 0;
    uint8_t seq = 0;
    const uint8_t* payload = nullptr;
    std::size_t len = 0;
};

// Byte-at-a-time frame parser with resynchronisation. A candidate frame is a sync byte
// followed by a known msg_id whose payload size equals len; it is accepted only if its CRC
// matches. On a CRC failure only the sync byte is dropped and the search resumes at the next
// byte (the bytes are kept in the buffer), so garbage or a truncated frame never hides a good
// frame that follows it. Usage:
//   if (parser.push(b)) { do { handle(parser.frame()); } while (parser.next()); }
// A parser may accept only the messages of one direction (the firmware's command parser:
// FrameParser(FrameParser::Accept::host_to_board)); other ids are then treated as garbage.
class FrameParser {
public:
    enum class Accept : uint8_t { any, board_to_host, host_to_board };
    explicit FrameParser(Accept accept = Accept::any) : accept_(accept) {}
    // Adds one byte; true when a complete, CRC-checked frame is available in frame().
    bool push(uint8_t byte);
    // The same for the first bytes of data[0..len): takes them up to the next byte at which the
    // parser has a decision to make (the end of a frame's header, the end of the frame; one
    // byte of anything else), sets *used to how many (at least one if len > 0) and returns what
    // push() of the last of them would: the frames and counters are those of push() byte by
    // byte, with one call per frame part instead of one per byte.
    bool push_some(const uint8_t* data, std::size_t len, std::size_t* used);
    // Releases the current frame and looks for another complete frame among the bytes
    // already buffered (possible after a CRC failure); true if one is available.
    bool next();
    const FrameView& frame() const { return frame_; }
    // Decodes the current frame as Msg; false if it is another message.
    template <class Msg>
    bool decode_as(Msg* msg) const {
        return ready_ && frame_.msg_id == Msg::kId && decode(frame_.payload, frame_.len, msg);
    }
    // Forgets buffered bytes, counters and the last sequence number (keeps the Accept filter).
    void reset();

    uint32_t frames() const { return frames_; }
    uint32_t crc_failures() const { return crc_failures_; }
    uint32_t bytes_discarded() const { return bytes_discarded_; }
    // Frames lost according to the sequence numbers of consecutive accepted frames (the step
    // into a restart is not counted).
    uint32_t seq_gaps() const { return seq_gaps_; }
    // Board restarts: Telemetry frames flagged streaming_restarted after the first Telemetry frame,
    // and TelemetryBatch frames whose first sample index is behind the previous batch's.
    uint32_t restarts() const { return restarts_; }

private:
    bool scan();
    void drop(std::size_t count);
    bool accepts(uint8_t msg_id) const;

    Accept accept_ = Accept::any;
    uint8_t buf_[kMaxFrameSize] = {};
    std::size_t n_ = 0;
    bool ready_ = false;
    bool have_seq_ = false;
    bool have_telemetry_ = false;
    bool have_index_ = false;   // a TelemetryBatch seen: last_index_ is its first sample index
    uint32_t last_index_ = 0;
    uint8_t last_seq_ = 0;
    FrameView frame_{};
    uint32_t frames_ = 0;
    uint32_t crc_failures_ = 0;
    uint32_t bytes_discarded_ = 0;
    uint32_t seq_gaps_ = 0;
    uint32_t restarts_ = 0;
};

// ------------------------------------------------------------------ XBee API transmit request

constexpr uint8_t kXbeeStart = 0x7E;
constexpr uint8_t kXbeeEscape = 0x7D;
constexpr uint8_t kXbeeTransmitRequest = 0x10;
// 0x7E, length (2), type, frame id, dest64 (8), dest16 (2), radius, options ... checksum
constexpr std::size_t kXbeeTxOverhead = link::kApiTxOverhead;  // messages.toml [link]
// Largest RF payload this packer holds. A Zigbee unicast carries at most 84 bytes without
// fragmentation or encryption (XBee Pro S2C; larger payloads are fragmented), hence the
// default max_rf_payload below.
constexpr std::size_t kXbeeMaxRfPayload = 255;

// Worst-case size of a 0x10 request carrying rf_len bytes (every byte after 0x7E escaped).
constexpr std::size_t xbee_tx_max_size(std::size_t rf_len, bool escaped) {
    return escaped ? 1 + 2 * (kXbeeTxOverhead - 1 + rf_len) : kXbeeTxOverhead + rf_len;
}

struct XbeeTxOptions {
    uint64_t dest64 = 0x0000000000000000ULL;  // 0: the coordinator
    uint16_t dest16 = 0xFFFE;                 // unknown 16-bit address
    uint8_t radius = 0;                       // maximum hops (0: network maximum)
    uint8_t options = 0;
    uint8_t frame_id = 0;                                    // 0: no transmit status (0x8B) is sent back
    bool escaped = false;                                    // API mode 2 (AP=2)
    std::size_t max_rf_payload = link::kZigbeeMaxRfPayload;  // <= kXbeeMaxRfPayload
};

// Writes one API 0x10 transmit request carrying rf[0..rf_len) into out[0..cap); returns
// its length, or 0 if it does not fit (or rf_len is 0 or above kXbeeMaxRfPayload).
std::size_t xbee_transmit_request(const XbeeTxOptions& opt, const uint8_t* rf, std::size_t rf_len,
                                  uint8_t* out, std::size_t cap);

// Packs several frames into one RF payload and emits them as one transmit request.
class XbeePacker {
public:
    explicit XbeePacker(const XbeeTxOptions& opt) : opt_(opt) {}
    // Appends a whole frame to the pending RF payload; false (nothing appended) if it would
    // exceed max_rf_payload: flush() first.
    bool add(const uint8_t* frame, std::size_t len);
    std::size_t pending_bytes() const { return n_; }
    std::size_t pending_frames() const { return frames_; }
    // Writes the pending payload as one 0x10 request into out[0..cap) and clears it. Returns
    // the request length; 0 if nothing is pending or cap is too small (then nothing is cleared).
    std::size_t flush(uint8_t* out, std::size_t cap);

private:
    XbeeTxOptions opt_;
    uint8_t rf_[kXbeeMaxRfPayload] = {};
    std::size_t n_ = 0;
    std::size_t frames_ = 0;
};

}  // namespace proto
}  // namespace rfv
