// XBee API receive side: extracts the RF data of 0x90 Zigbee Receive Packet frames from the
// radio UART stream, so that host commands sent through an XBee in API mode reach the frame
// parser. Frame: 0x7E, length u16 big-endian (frame data bytes), frame data (type 0x90, 64-bit
// source, 16-bit source, options, RF data...), checksum 0xFF - (sum of frame data bytes mod 256).
// 0x8B transmit statuses (frame id, 16-bit destination, retry count, delivery status, discovery
// status) are counted, delivered (status 0) or failed (any other); other frame types are skipped.
//
// API mode 1 (AP=1, unescaped): a bad checksum drops the 0x7E and resynchronises at the next byte.
// API mode 2 (AP=2, escaped): every byte after the 0x7E that is 0x7E, 0x7D, 0x11 or 0x13 arrives
// as 0x7D followed by the byte XOR 0x20 (length and checksum included; the checksum is over the
// unescaped frame data), so a raw 0x7E always starts a frame: the bytes are unescaped as they
// arrive, a raw 0x7E restarts the frame, and a broken frame is skipped up to the next raw 0x7E.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rfv {

class XbeeRx {
public:
    static constexpr size_t kMaxFrame = 128;
    // escaped: API mode 2 (AP=2); keeps the setting across reset().
    void set_escaped(bool escaped) { escaped_ = escaped; reset(); }
    bool escaped() const { return escaped_; }
    void reset() { n_ = 0; bad_ = 0; in_frame_ = false; esc_ = false; tx_ok_ = tx_failed_ = 0; }
    // Adds a byte; returns true when a 0x90 frame completed: its RF data is data()[0..len()).
    // Usage: if (rx.push(b)) { do { use(rx.data(), rx.len()); } while (rx.next()); }
    bool push(uint8_t b);
    // The same for the first bytes of data[0..len): takes them up to the next byte at which the
    // receiver has a decision to make (API mode 1: the end of a frame's length field, the end
    // of the frame; API mode 2: one byte), sets *used to how many (at least one if len > 0)
    // and returns what push() of the last of them would: the frames and counters are those of
    // push() byte by byte.
    bool push_some(const uint8_t* data, size_t len, size_t* used);
    // Looks for another complete frame among the bytes already buffered.
    bool next() { return escaped_ ? false : scan(); }
    const uint8_t* data() const { return rf_; }
    size_t len() const { return rf_len_; }
    uint32_t bad_frames() const { return bad_; }
    uint32_t tx_status_ok() const { return tx_ok_; }
    uint32_t tx_status_failed() const { return tx_failed_; }

private:
    bool scan();
    void other_frame(const uint8_t* data, size_t len);  // frame data of a valid non-0x90 frame
    bool push_escaped(uint8_t b);
    void drop(size_t k);
    uint8_t buf_[kMaxFrame + 4] = {};
    uint8_t rf_[kMaxFrame] = {};
    size_t n_ = 0;
    size_t rf_len_ = 0;
    uint32_t bad_ = 0;
    uint32_t tx_ok_ = 0, tx_failed_ = 0;
    bool escaped_ = false;
    bool in_frame_ = false;  // API mode 2: a raw 0x7E was seen and the frame is not finished
    bool esc_ = false;       // API mode 2: the previous byte was 0x7D
};

}  // namespace rfv
