// XBee API modes 1 and 2 through the core: the host-to-board golden streams
// (protocol/command_vectors, written by protocol/make_command_vectors.py) are executed
// command by command, and the core's answers in API mode 2 are escaped 0x10 requests whose
// unescaped form is the API mode 1 request.
#include <catch2/catch.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "rfv/config.hpp"
#include "rfv/core.hpp"
#include "rfv/xbee_rx.hpp"
#include "rfv_frame.hpp"

using namespace rfv;

namespace {
std::vector<uint8_t> read_vector(const std::string& name) {
    std::vector<uint8_t> out;
    FILE* f = std::fopen((std::string(RFV_VECTORS_DIR) + "/../command_vectors/" + name).c_str(), "rb");
    if (!f) return out;
    int c;
    while ((c = std::fgetc(f)) != EOF) out.push_back(uint8_t(c));
    std::fclose(f);
    return out;
}

// commands.csv: header, then code,arg,seq per line
std::vector<int> expected_seqs() {
    std::vector<int> seqs;
    const std::vector<uint8_t> text = read_vector("commands.csv");
    std::string s(text.begin(), text.end());
    size_t pos = s.find('\n');
    while (pos != std::string::npos && pos + 1 < s.size()) {
        const size_t end = s.find('\n', pos + 1);
        const std::string line = s.substr(pos + 1, end - pos - 1);
        seqs.push_back(std::stoi(line.substr(line.rfind(',') + 1)));
        pos = end;
    }
    return seqs;
}

// The RF data of every 0x10 request in an API byte stream (escaped: API mode 2), and whether
// an escape occurred.
std::vector<uint8_t> rf_of_requests(const std::vector<uint8_t>& in, bool escaped, int* escapes) {
    std::vector<uint8_t> plain;
    for (size_t i = 0; i < in.size(); ++i) {
        if (escaped && in[i] == 0x7D) {
            plain.push_back(uint8_t(in[++i] ^ 0x20));
            ++*escapes;
        } else {
            plain.push_back(in[i]);
        }
    }
    std::vector<uint8_t> rf;
    size_t i = 0;
    while (i + 4 <= plain.size()) {
        REQUIRE(plain[i] == 0x7E);
        const size_t len = (size_t(plain[i + 1]) << 8) | plain[i + 2];
        REQUIRE(i + 4 + len <= plain.size());
        unsigned sum = 0;
        for (size_t k = 0; k <= len; ++k) sum += plain[i + 3 + k];
        CHECK((sum & 0xFF) == 0xFF);
        if (plain[i + 3] == 0x10) rf.insert(rf.end(), plain.begin() + long(i + 17), plain.begin() + long(i + 3 + len));
        i += len + 4;
    }
    CHECK(i == plain.size());
    return rf;
}

std::vector<int> ack_seqs(Core& core, bool escaped, int* escapes) {
    std::vector<uint8_t> out(8192);
    out.resize(core.take_radio_tx(out.data(), out.size()));
    const std::vector<uint8_t> rf = rf_of_requests(out, escaped, escapes);
    proto::FrameParser p;
    std::vector<int> seqs;
    for (uint8_t b : rf) {
        if (!p.push(b)) continue;
        do {
            proto::Ack a;
            if (p.decode_as(&a)) seqs.push_back(a.cmd_seq);
        } while (p.next());
    }
    return seqs;
}
}  // namespace

TEST_CASE("API modes 1 and 2: every command of the golden stream executed and acknowledged") {
    const std::vector<int> want = expected_seqs();
    REQUIRE(want.size() == 12);
    for (int mode = 1; mode <= 2; ++mode) {
        const std::vector<uint8_t> in = read_vector(mode == 1 ? "commands_api1.bin" : "commands_api2.bin");
        REQUIRE(!in.empty());
        Config cfg = default_config();
        cfg.xbee_mode = uint8_t(mode);
        cfg.stream_at_boot = 0;
        Core core(cfg);
        // byte by byte, polled after each byte: frame boundaries anywhere
        for (uint8_t b : in) {
            core.feed_radio(&b, 1);
            core.poll(1000);
        }
        rfv_state s;
        core.get_state(&s);
        CHECK(s.commands == 12);
        CHECK(s.acks_sent == 12);
        int escapes = 0;
        CHECK(ack_seqs(core, mode == 2, &escapes) == want);
        if (mode == 2) CHECK(escapes >= 4);  // acks carry cmd_seq 0x7E, 0x7D, 0x11, 0x13
    }
}

TEST_CASE("API mode 2 stream read as API mode 1 loses the frames with escapes") {
    Config cfg = default_config();
    cfg.xbee_mode = 1;
    cfg.stream_at_boot = 0;
    Core core(cfg);
    const std::vector<uint8_t> in = read_vector("commands_api2.bin");
    core.feed_radio(in.data(), in.size());
    core.poll(1000);
    rfv_state s;
    core.get_state(&s);
    CHECK(s.commands < 12);
}

TEST_CASE("XbeeRx API mode 2: a raw 0x7E restarts a frame, a broken one is skipped") {
    XbeeRx rx;
    rx.set_escaped(true);
    // 0x90 frame with RF data {0x7E, 0x11}: escaped as 7D 5E, 7D 31
    std::vector<uint8_t> frame = {0x7E, 0x00, 0x0E, 0x90, 0, 0, 0, 0, 0, 0, 0, 0, 0xFF, 0xFE, 0x01, 0x7D, 0x5E, 0x7D, 0x31};
    unsigned sum = 0x90 + 0xFF + 0xFE + 0x01 + 0x7E + 0x11;
    frame.push_back(uint8_t(0xFF - (sum & 0xFF)));
    std::vector<uint8_t> cut(frame.begin(), frame.begin() + 9);  // cut short by the next 0x7E
    int got = 0;
    for (const auto* v : {&cut, &frame}) {
        for (uint8_t b : *v) {
            if (rx.push(b)) {
                ++got;
                REQUIRE(rx.len() == 2);
                CHECK(rx.data()[0] == 0x7E);
                CHECK(rx.data()[1] == 0x11);
            }
        }
    }
    CHECK(got == 1);
    CHECK(rx.bad_frames() == 1);
    std::vector<uint8_t> bad = frame;
    bad.back() = uint8_t(bad.back() ^ 1);  // wrong checksum
    for (uint8_t b : bad) CHECK_FALSE(rx.push(b));
    CHECK(rx.bad_frames() == 2);
}
