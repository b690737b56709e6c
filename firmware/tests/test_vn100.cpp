// VN-100 parser (known values, CRC failures, truncation, ASCII lines) and boot configuration.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "rfv/vn100_config.hpp"
#include "rfv/vn100_parser.hpp"
#include "vn100_packets.hpp"

using namespace rfv;

namespace {
struct Feed {
    Vn100Parser p;
    int samples = 0;
    std::vector<std::string> lines;
    void bytes(const std::vector<uint8_t>& b) {
        for (uint8_t c : b) {
            p.push(c);
            for (;;) {
                auto ev = p.next();
                if (ev == Vn100Parser::Event::None) break;
                if (ev == Vn100Parser::Event::Sample) ++samples;
                else lines.emplace_back(p.line());
            }
        }
    }
};
const float kYpr[3] = {10.5f, -2.25f, 3.0f};
const float kRate[3] = {0.125f, -0.5f, 1.75f};
}  // namespace

TEST_CASE("CRC-16 of the VN-100 (poly 0x1021, init 0): check value 0x31C3") {
    const uint8_t s[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    CHECK(vn100_crc16(s, 9) == 0x31C3);
    // one CRC function (protocol runtime) for the VN-100 (init 0) and our frames (init 0xFFFF)
    CHECK(proto::crc16(s, 9, 0) == 0x31C3);
    CHECK(proto::crc16(s, 9) == 0x29B1);
    CHECK(proto::crc16(s + 4, 5, proto::crc16(s, 4, 0)) == 0x31C3);  // continuing
}

TEST_CASE("a packet with known values: layout, values, 38 bytes, CRC over group..crc is 0") {
    const auto pkt = vn100_packet(123456789012ull, kYpr, kRate);
    REQUIRE(pkt.size() == 38);
    CHECK(vn100_crc16(pkt.data() + 1, 37) == 0);
    Feed f;
    f.bytes(pkt);
    REQUIRE(f.samples == 1);
    const Vn100Sample& s = f.p.sample();
    CHECK(s.time_startup_ns == 123456789012ull);
    CHECK(s.ypr_deg[0] == 10.5f);
    CHECK(s.ypr_deg[1] == -2.25f);
    CHECK(s.ypr_deg[2] == 3.0f);
    CHECK(s.rate[0] == 0.125f);
    CHECK(s.rate[1] == -0.5f);
    CHECK(s.rate[2] == 1.75f);
    CHECK(f.p.crc_errors() == 0);
}

TEST_CASE("a corrupted packet is rejected and counted, the next one is accepted") {
    auto bad = vn100_packet(1, kYpr, kRate);
    bad[20] ^= 0x04;
    Feed f;
    f.bytes(bad);
    CHECK(f.samples == 0);
    CHECK(f.p.crc_errors() == 1);
    f.bytes(vn100_packet(2, kYpr, kRate));
    CHECK(f.samples == 1);
    CHECK(f.p.sample().time_startup_ns == 2);
}

TEST_CASE("a truncated packet followed by a good one: one CRC error, the good one is found") {
    auto first = vn100_packet(1, kYpr, kRate);
    first.resize(21);
    Feed f;
    f.bytes(first);
    f.bytes(vn100_packet(7, kYpr, kRate));
    CHECK(f.samples == 1);
    CHECK(f.p.sample().time_startup_ns == 7);
    CHECK(f.p.crc_errors() == 1);
}

TEST_CASE("ASCII replies between binary packets; a bad checksum is dropped") {
    const std::string good = "$VNWRG,06,0*6C\r\n";
    const std::string bad = "$VNWRG,06,0*6D\r\n";
    Feed f;
    f.bytes(vn100_packet(1, kYpr, kRate));
    f.bytes(std::vector<uint8_t>(bad.begin(), bad.end()));
    f.bytes(std::vector<uint8_t>(good.begin(), good.end()));
    f.bytes(vn100_packet(2, kYpr, kRate));
    CHECK(f.samples == 2);
    REQUIRE(f.lines.size() == 1);
    CHECK(f.lines[0] == "VNWRG,06,0");
    CHECK(f.p.bad_lines() == 1);
}

namespace {
std::string poll_cmd(Vn100Configurator& c, uint64_t now) {
    char buf[64];
    const size_t n = c.poll(now, buf, sizeof buf);
    return std::string(buf, n);
}
}  // namespace

namespace {
// Drives the configurator to OK at the configured baud (921600), port 1; returns the time.
uint64_t configure_ok(Vn100Configurator& c, uint64_t t = 0) {
    CHECK(poll_cmd(c, t) == "$VNRRG,01*72\r\n");
    c.on_line("VNRRG,01,VN-100T-CR", 19, t + 1000);
    CHECK(poll_cmd(c, t + 1000) == "$VNWRG,06,0*6C\r\n");
    c.on_line("VNWRG,06,0", 10, t + 2000);
    CHECK(poll_cmd(c, t + 2000) == "$VNWRG,75,1,1,01,0029*7E\r\n");
    c.on_line("VNWRG,75,1,1,01,0029", 20, t + 3000);
    c.on_sample(t + 4000);
    return t + 4000;
}
}  // namespace

TEST_CASE("boot configuration: model read, ASCII off, binary output on port 1, first sample") {
    Vn100Configurator c;
    c.configure(1, 50, 3, 921600);
    CHECK(c.state() == InsState::Configuring);
    CHECK(c.uart_baud() == 921600);
    configure_ok(c);
    CHECK(c.state() == InsState::Ok);
    CHECK(c.retries() == 0);
    CHECK(c.found_baud() == 921600);
    CHECK(c.port() == 1);
    CHECK(std::string(c.model()) == "VN-100T-CR");
    CHECK(!c.saved());
}

TEST_CASE("factory VN-100 at 115200: found by the baud search, switched to ins_baud, not saved") {
    // Defect: the firmware never wrote register 5, so a sensor at its factory 115200 baud was
    // never heard at the configured 921600.
    Vn100Configurator c;
    c.configure(1, 50, 3, 921600);
    CHECK(poll_cmd(c, 0) == "$VNRRG,01*72\r\n");  // at 921600: nothing comes back
    CHECK(poll_cmd(c, 5867).empty());  // 5 ms + 2 x 400 bits at 921600 baud = 5868 us
    CHECK(poll_cmd(c, 5868) == "$VNRRG,01*72\r\n");
    CHECK(c.uart_baud() == 115200);  // the next baud of the search
    c.on_line("VNRRG,01,VN-100T-CR", 19, 51000);
    CHECK(c.found_baud() == 115200);
    CHECK(poll_cmd(c, 51000) == "$VNWRG,05,921600*53\r\n");
    CHECK(c.uart_baud() == 115200);  // the sensor answers at the old baud
    c.on_line("VNWRG,05,921600", 15, 52000);
    CHECK(c.uart_baud() == 921600);
    CHECK(poll_cmd(c, 52000) == "$VNWRG,06,0*6C\r\n");
    c.on_line("VNWRG,06,0", 10, 53000);
    poll_cmd(c, 53000);
    c.on_line("VNWRG,75,1,1,01,0029", 20, 54000);
    c.on_sample(55000);
    CHECK(c.state() == InsState::Ok);
    CHECK(c.retries() == 0);  // other bauds are a search, not retries
    CHECK(!c.saved());
    // saved only when asked
    CHECK(c.request_save());
    CHECK(poll_cmd(c, 56000) == "$VNWNV*57\r\n");
    c.on_line("VNWNV", 5, 57000);
    CHECK(c.saved());
    CHECK(c.state() == InsState::Ok);
}

TEST_CASE("sensor wired on its serial port 2: output on port 1 gives no sample, port 2 does") {
    // Defect: the binary output went to serial port 1 only; a VN-100 wired on port 2 never sent
    // a sample to the board.
    Vn100Configurator c;
    c.configure(1, 50, 3, 921600);
    poll_cmd(c, 0);
    c.on_line("VNRRG,01,VN-100T-CR", 19, 1000);
    poll_cmd(c, 1000);
    c.on_line("VNWRG,06,0", 10, 2000);
    CHECK(poll_cmd(c, 2000) == "$VNWRG,75,1,1,01,0029*7E\r\n");
    c.on_line("VNWRG,75,1,1,01,0029", 20, 3000);
    CHECK(poll_cmd(c, 52999).empty());  // waiting for a sample
    CHECK(poll_cmd(c, 53000) == "$VNWRG,75,2,1,01,0029*7D\r\n");
    c.on_line("VNWRG,75,2,1,01,0029", 20, 54000);
    c.on_sample(55000);
    CHECK(c.state() == InsState::Ok);
    CHECK(c.port() == 2);
}

TEST_CASE("an output rate that does not fit the baud is refused before the sensor refuses it") {
    // Defect: 800 Hz binary output (38 bytes, 304 kbit/s) at 115200 baud was written anyway; the
    // sensor answers VNERR 12 (0C) and the firmware retried it as an unexplained rejection.
    CHECK(Vn100Configurator::rate_fits(1, 460800));
    CHECK(!Vn100Configurator::rate_fits(1, 230400));
    CHECK(!Vn100Configurator::rate_fits(2, 115200));  // 400 Hz: 152 kbit/s
    CHECK(Vn100Configurator::rate_fits(3, 115200));   // 267 Hz: 101 kbit/s
    Vn100Configurator c;
    c.configure(1, 50, 3, 115200);
    poll_cmd(c, 0);
    c.on_line("VNRRG,01,VN-100T-CR", 19, 1000);
    CHECK(c.state() == InsState::RateExceedsBaud);
    CHECK(poll_cmd(c, 1000).empty());
    CHECK(poll_cmd(c, 5000000).empty());  // it stays refused (the configuration has to change)
    // and if the sensor says so itself (VNERR 0C, in hex as it sends it), the same state
    Vn100Configurator d;
    d.configure(1, 50, 3, 921600);
    poll_cmd(d, 0);
    d.on_line("VNRRG,01,VN-100T-CR", 19, 1000);
    poll_cmd(d, 1000);
    d.on_line("VNWRG,06,0", 10, 2000);
    poll_cmd(d, 2000);
    d.on_line("VNERR,0C", 8, 3000);  // port 1: the unwired port at a lower baud; try port 2
    CHECK(d.state() == InsState::Configuring);
    CHECK(poll_cmd(d, 3000) == "$VNWRG,75,2,1,01,0029*7D\r\n");
    d.on_line("VNERR,0C", 8, 4000);
    CHECK(d.state() == InsState::RateExceedsBaud);
}

TEST_CASE("no reply at any baud: NOT_ANSWERING, then the search again every second") {
    Vn100Configurator c;
    c.configure(1, 50, 3, 921600);
    uint64_t t = 0;
    int probes = 0;
    uint64_t gave_up = 0;
    for (; t < 600000; t += 1000) {
        probes += poll_cmd(c, t) == "$VNRRG,01*72\r\n";
        if (!gave_up && c.state() == InsState::NotAnswering) gave_up = t;
    }
    CHECK(probes == 9);  // 921600, then the eight other bauds
    // 5 ms + 800 bits at each baud (9600: capped at the 50 ms reply time-out), on a 1 ms grid
    CHECK(gave_up == 188000);
    CHECK(c.state() == InsState::NotAnswering);
    CHECK(poll_cmd(c, gave_up + 999000).empty());
    CHECK(c.uart_baud() == 9600);  // the last baud tried
    CHECK(poll_cmd(c, gave_up + 1000000) == "$VNRRG,01*72\r\n");  // a second after giving up
    CHECK(c.uart_baud() == 921600);
    c.on_line("VNRRG,01,VN-100T-CR", 19, gave_up + 1001000);
    CHECK(poll_cmd(c, gave_up + 1001000) == "$VNWRG,06,0*6C\r\n");
    CHECK(c.found_baud() == 921600);
}

TEST_CASE("VNERR replies to a write: retried, then CONFIG_REJECTED") {
    Vn100Configurator c;
    c.configure(1, 50, 2, 921600);
    poll_cmd(c, 0);
    c.on_line("VNRRG,01,VN-100T-CR", 19, 500);
    poll_cmd(c, 500);
    for (int i = 0; i < 3; ++i) {
        c.on_line("VNERR,07", 8, 1000u + i);
        poll_cmd(c, 1000u + i);
    }
    CHECK(c.state() == InsState::ConfigRejected);
    CHECK(c.retries() == 2);
}

TEST_CASE("a VN-100 that goes silent after configuration is NOT_ANSWERING and searched for again") {
    Vn100Configurator c;
    c.configure(1, 50, 3, 921600);
    const uint64_t t = configure_ok(c);
    CHECK(poll_cmd(c, t + 100000).empty());
    CHECK(c.state() == InsState::Ok);
    CHECK(poll_cmd(c, t + 100001) == "$VNRRG,01*72\r\n");
    CHECK(c.state() == InsState::NotAnswering);
}

TEST_CASE("replies with a 16-bit CRC (register 30) are accepted like 8-bit ones") {
    // Defect: only "*hh" replies were accepted; a VN-100 set to CRC-16 replies ("*hhhh") was
    // never heard.
    Feed f;
    const std::string body = "VNRRG,01,VN-100T-CR";
    const uint16_t crc = vn100_crc16(reinterpret_cast<const uint8_t*>(body.data()), body.size());
    char tail[8];
    std::snprintf(tail, sizeof tail, "*%04X\r\n", crc);
    const std::string line = "$" + body + tail;
    f.bytes(std::vector<uint8_t>(line.begin(), line.end()));
    REQUIRE(f.lines.size() == 1);
    CHECK(f.lines[0] == body);
    std::string bad = line;
    bad[bad.size() - 3] = bad[bad.size() - 3] == '0' ? '1' : '0';  // one hex digit wrong
    f.bytes(std::vector<uint8_t>(bad.begin(), bad.end()));
    CHECK(f.lines.size() == 1);
    CHECK(f.p.bad_lines() == 1);
}
