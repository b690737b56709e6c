// VN-100 boot configuration state machine (ASCII register commands, VN-100 user manual). A VN-100
// from the factory talks at 115200 baud on whichever of its serial ports 1 or 2 is wired, may
// answer with 16-bit CRC checksums (register 30) and sends ASCII output; the sequence copes with
// all of that:
//   probe:    "$VNRRG,01*XX" (model register) at each baud of kBauds in turn, starting with the
//             configured ins_baud, until a reply comes (the board's UART follows uart_baud());
//             each baud waits 5 ms plus twice a 40-character reply's time at that baud (5.9 ms
//             at 921600, 12 ms at 115200, 88 ms at 9600), at most ins_reply_timeout_ms;
//   check:    the binary output (kPacketBytes per sample at 800 / rate_div Hz, 10 bits per byte)
//             must fit ins_baud, else RATE_EXCEEDS_BAUD (the sensor would answer VNERR 12);
//   baud:     "$VNWRG,05,<ins_baud>*XX" when it was found at another baud; the sensor answers at
//             the old baud and switches, then the UART switches (not saved: see save below);
//   ascii:    "$VNWRG,06,0*XX" (Async Data Output Type off on the port in use);
//   output:   "$VNWRG,75,<port>,<div>,01,0029*XX" (Binary Output Register 1: AsyncMode = serial
//             port 1, RateDivisor, common group, TimeStartup | YawPitchRoll | AngularRate), then
//             a binary sample must arrive within kPortWaitUs; if none, the same with port 2 (the
//             other wiring; also when port 1 answers VNERR 0C: it is the unwired port, still at
//             a lower baud). The port whose samples arrive is port().
//   save:     "$VNWNV*XX" (write settings to flash), only when request_save() asked for it.
// Each command ends in "\r\n" with the 8-bit XOR checksum; the parser accepts replies with either
// checksum (*XX or *XXXX). A reply echoing the command (or for a read, "VNRRG,01,<model>")
// completes a step; "VNERR,<hex code>" or no reply within ins_reply_timeout_ms retries it
// (retries()). After ins_max_retries retries of one step without any reply the state is
// NOT_ANSWERING, after that many VNERR replies CONFIG_REJECTED; error 0C (insufficient baud rate)
// to the port-2 output write is RATE_EXCEEDS_BAUD at once. NOT_ANSWERING and CONFIG_REJECTED try the
// whole sequence again every second (a VN-100 powered up late is still found);
// RATE_EXCEEDS_BAUD waits for restart() (the configuration has to change). Once OK, if no valid
// binary sample arrives for 100 ms the VN-100 is taken as lost (NOT_ANSWERING) and searched for
// again.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rfv {

enum class InsState : uint8_t {
    Configuring = 0,
    Ok = 1,
    NotAnswering = 2,
    ConfigRejected = 3,
    RateExceedsBaud = 4,
};

class Vn100Configurator {
public:
    static constexpr uint32_t kRestartUs = 1000000;  // retry period after giving up
    static constexpr uint32_t kLostUs = 100000;      // no sample for this long in OK: lost
    static constexpr uint32_t kPortWaitUs = 50000;   // output written: first sample within this
    static constexpr uint32_t kPacketBytes = 38;     // binary packet of Vn100Parser
    static constexpr uint32_t kProbeReply = 40;      // characters of the longest model reply
    static constexpr int kNumBauds = 9;
    // The VN-100's baud rates (register 5), most likely first after ins_baud: the factory 115200.
    static constexpr uint32_t kBauds[kNumBauds] = {115200, 921600, 460800, 230400, 128000,
                                                   57600,  38400,  19200,  9600};

    enum class Step : uint8_t { Probe = 0, Baud = 1, Ascii = 2, Output = 3, WaitSample = 4, Save = 5, Idle = 6 };

    void configure(uint16_t rate_div, uint16_t reply_timeout_ms, uint16_t max_retries, uint32_t ins_baud);
    void reset();
    // Search and configure again from the start (INS_RECONFIGURE).
    void restart(uint64_t now_us);
    // Write the settings to the sensor's flash once configured ($VNWNV). False if not OK now.
    bool request_save();
    // Writes at most one command into out (capacity cap); returns its length (0: nothing to send).
    size_t poll(uint64_t now_us, char* out, size_t cap);
    // An ASCII line from the parser (between '$' and '*', checksum verified).
    void on_line(const char* body, size_t len, uint64_t now_us);
    // A valid binary sample arrived.
    void on_sample(uint64_t now_us);

    InsState state() const { return state_; }
    int step() const { return int(step_); }
    uint32_t retries() const { return retries_; }
    // Baud the board must run the VN-100 UART at now.
    uint32_t uart_baud() const { return uart_baud_; }
    bool found() const { return found_baud_ != 0; }
    uint32_t found_baud() const { return found_baud_; }
    uint8_t port() const { return port_; }
    const char* model() const { return model_; }  // NUL-terminated, at most 12 characters
    bool saved() const { return saved_; }
    // True if kPacketBytes at 800 / rate_div Hz fit `baud` (8N1: 10 bits per byte).
    static bool rate_fits(uint16_t rate_div, uint32_t baud);

private:
    size_t format(char* out, size_t cap) const;
    void begin(uint64_t now_us);
    void go(Step s);
    void fail_attempt(uint64_t now_us, bool rejected);
    void give_up(uint64_t now_us, InsState st);
    void next_probe(uint64_t now_us);
    uint32_t probe_timeout_us() const;

    uint16_t rate_div_ = 1;
    uint32_t ins_baud_ = 921600;
    uint32_t timeout_us_ = 50000;
    uint16_t max_retries_ = 3;
    InsState state_ = InsState::Configuring;
    Step step_ = Step::Probe;
    bool started_ = false;
    bool waiting_ = false;   // a command is out, reply pending
    bool send_now_ = false;  // send the current step at the next poll
    uint16_t attempt_fails_ = 0;
    uint16_t attempt_errs_ = 0;
    uint64_t sent_us_ = 0;
    uint64_t restart_at_us_ = 0;
    bool idle_ = false;  // given up for now, restart at restart_at_us_ (never if hold_)
    bool hold_ = false;
    uint64_t last_sample_us_ = 0;
    bool have_sample_ = false;
    uint32_t retries_ = 0;
    int probe_ = 0;  // index into the probe order (ins_baud, then kBauds without it)
    uint32_t uart_baud_ = 921600;
    uint32_t found_baud_ = 0;
    uint8_t port_ = 0;
    uint8_t try_port_ = 1;
    char model_[13] = {};
    bool save_requested_ = false;
    bool saved_ = false;
};

}  // namespace rfv
