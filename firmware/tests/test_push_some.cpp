// The receive parsers fed a run of bytes at a time (push_some, the core's poll) against the same
// parsers fed byte by byte (push): on seeded random streams of good and broken packets, lines,
// frames and garbage, cut into random runs, both give the same events in the same order with the
// same contents, and the same counters.
#include <catch2/catch.hpp>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "rfv/vn100_parser.hpp"
#include "rfv/xbee_rx.hpp"
#include "rfv_frame.hpp"
#include "vn100_packets.hpp"

using namespace rfv;

namespace {

using Bytes = std::vector<uint8_t>;

void append(Bytes* out, const Bytes& b) { out->insert(out->end(), b.begin(), b.end()); }

// A piece of stream that may be cut, corrupted or truncated.
void mangle(Bytes* piece, std::mt19937* rng) {
    std::uniform_int_distribution<int> what(0, 9);
    const int w = what(*rng);
    if (piece->empty()) return;
    std::uniform_int_distribution<size_t> at(0, piece->size() - 1);
    if (w == 0)
        piece->resize(at(*rng));  // truncated
    else if (w == 1)
        (*piece)[at(*rng)] ^= uint8_t(1 + (*rng)() % 255);  // a corrupted byte
}

Bytes garbage(std::mt19937* rng) {
    Bytes g((*rng)() % 12);
    for (auto& b : g) b = uint8_t((*rng)());
    return g;
}

std::string hex2(unsigned v) {
    const char* d = "0123456789ABCDEF";
    return std::string{d[(v >> 4) & 15], d[v & 15]};
}

Bytes vn_line(std::mt19937* rng) {
    std::string body = "VNRRG,";
    const size_t n = (*rng)() % 140;  // some beyond the parser's 120-byte line
    for (size_t i = 0; i < n; ++i) body += char('0' + (*rng)() % 43);
    uint8_t x = 0;
    for (char c : body) x ^= uint8_t(c);
    const std::string line = "$" + body + "*" + hex2(x) + "\r\n";
    return Bytes(line.begin(), line.end());
}

// VN-100 stream: binary packets, ASCII lines (some too long), garbage, some of each broken.
Bytes vn_stream(uint32_t seed, size_t pieces) {
    std::mt19937 rng(seed);
    Bytes s;
    for (size_t i = 0; i < pieces; ++i) {
        Bytes p;
        const unsigned k = rng() % 6;
        if (k <= 2) {
            const float ypr[3] = {float(rng() % 360), 1.5f, -2.0f}, rate[3] = {0.25f, float(i), -1.0f};
            p = vn100_packet(uint64_t(i) * 1250000u, ypr, rate);
        } else if (k <= 4) {
            p = vn_line(&rng);
        } else {
            p = garbage(&rng);
        }
        mangle(&p, &rng);
        append(&s, p);
    }
    return s;
}

struct VnLog {
    std::vector<std::string> events;
    void sample(const Vn100Sample& v) {
        char b[160];
        std::snprintf(b, sizeof b, "S %llu %.9g %.9g %.9g %.9g %.9g %.9g",
                      (unsigned long long)v.time_startup_ns, double(v.ypr_deg[0]), double(v.ypr_deg[1]),
                      double(v.ypr_deg[2]), double(v.rate[0]), double(v.rate[1]), double(v.rate[2]));
        events.emplace_back(b);
    }
    void drain(Vn100Parser& p) {
        for (;;) {
            const auto ev = p.next();
            if (ev == Vn100Parser::Event::None) return;
            if (ev == Vn100Parser::Event::Sample)
                sample(p.sample());
            else
                events.push_back("L " + std::string(p.line(), p.line_len()));
        }
    }
};

// Cuts s into runs of random length (1 .. max_run), as the receive queue hands them over.
template <class F>
void in_runs(const Bytes& s, uint32_t seed, size_t max_run, F&& f) {
    std::mt19937 rng(seed);
    for (size_t i = 0; i < s.size();) {
        const size_t n = std::min(s.size() - i, size_t(1 + rng() % max_run));
        f(s.data() + i, n);
        i += n;
    }
}

}  // namespace

TEST_CASE("Vn100Parser: push_some gives the events and counters of push byte by byte") {
    for (uint32_t seed = 1; seed <= 40; ++seed) {
        const Bytes s = vn_stream(seed, 120);
        Vn100Parser a, b;
        VnLog la, lb;
        for (uint8_t c : s) {
            a.push(c);
            la.drain(a);
        }
        in_runs(s, seed * 7u, seed % 2 ? 64 : 300, [&](const uint8_t* d, size_t n) {
            for (size_t used = 0; used < n;) {
                const size_t k = b.push_some(d + used, n - used);
                REQUIRE(k >= 1);
                used += k;
                lb.drain(b);
            }
        });
        REQUIRE(la.events.size() > 20);
        CHECK(la.events == lb.events);
        CHECK(a.packets() == b.packets());
        CHECK(a.crc_errors() == b.crc_errors());
        CHECK(a.bad_lines() == b.bad_lines());
        CHECK(a.discarded() == b.discarded());
    }
}

namespace {

// One of our frames (any message id, sometimes a bad CRC or a wrong length), as the host sends.
Bytes rfv_frame(std::mt19937* rng) {
    const uint8_t ids[] = {proto::Command::kId, proto::Command::kId, proto::Reference::kId,
                           proto::Telemetry::kId, 0x7F};
    uint8_t payload[64];
    const uint8_t id = ids[(*rng)() % sizeof ids];
    size_t len = (*rng)() % 40;  // the right length most of the time
    if ((*rng)() % 4 != 0) {
        if (id == proto::Command::kId) len = proto::Command::kPayloadSize;
        if (id == proto::Reference::kId) len = proto::Reference::kPayloadSize;
    }
    for (size_t i = 0; i < len; ++i) payload[i] = uint8_t((*rng)());
    uint8_t out[proto::kMaxFrameSize];
    const size_t n = proto::write_frame(id, uint8_t((*rng)()), payload, len, out, sizeof out);
    return Bytes(out, out + n);
}

Bytes api_frame(const Bytes& rf, uint8_t type, bool escaped) {
    Bytes data = {type};
    if (type == 0x90) {
        for (int i = 0; i < 11; ++i) data.push_back(uint8_t(i * 17));
    } else {  // 0x8B: frame id, dest16, retries, delivery, discovery
        data = {0x8B, 0x01, 0xFF, 0xFE, 0x00, uint8_t(rf.empty() ? 0 : rf[0] & 1), 0x00};
    }
    if (type == 0x90) append(&data, rf);
    unsigned sum = 0;
    for (uint8_t b : data) sum += b;
    data.push_back(uint8_t(0xFF - (sum & 0xFF)));
    Bytes plain = {uint8_t(data.size() - 1 >> 8), uint8_t(data.size() - 1)};
    append(&plain, data);
    Bytes out = {0x7E};
    for (uint8_t b : plain) {
        if (escaped && (b == 0x7E || b == 0x7D || b == 0x11 || b == 0x13)) {
            out.push_back(0x7D);
            out.push_back(uint8_t(b ^ 0x20));
        } else {
            out.push_back(b);
        }
    }
    return out;
}

Bytes api_stream(uint32_t seed, size_t pieces, bool escaped) {
    std::mt19937 rng(seed);
    Bytes s;
    for (size_t i = 0; i < pieces; ++i) {
        Bytes p;
        const unsigned k = rng() % 8;
        if (k <= 4) {
            Bytes rf;
            for (unsigned f = 0; f <= rng() % 3; ++f) append(&rf, rfv_frame(&rng));
            p = api_frame(rf, 0x90, escaped);
        } else if (k <= 6) {
            p = api_frame(Bytes{uint8_t(rng())}, 0x8B, escaped);
        } else {
            p = garbage(&rng);
        }
        mangle(&p, &rng);
        append(&s, p);
    }
    return s;
}

struct RxLog {
    std::vector<Bytes> rf;
    std::vector<std::string> frames;
    proto::FrameParser parser{proto::FrameParser::Accept::host_to_board};
    void frame(const proto::FrameView& f) {
        frames.push_back(std::to_string(f.msg_id) + ":" + std::to_string(f.seq) + ":" +
                         std::string(reinterpret_cast<const char*>(f.payload), f.len));
    }
    void bytewise(const Bytes& b) {
        for (uint8_t c : b) {
            if (!parser.push(c)) continue;
            do frame(parser.frame());
            while (parser.next());
        }
    }
    void runs(const Bytes& b) {
        for (size_t used = 0; used < b.size();) {
            size_t k = 0;
            const bool got = parser.push_some(b.data() + used, b.size() - used, &k);
            REQUIRE(k >= 1);
            used += k;
            if (!got) continue;
            do frame(parser.frame());
            while (parser.next());
        }
    }
};

}  // namespace

TEST_CASE("XbeeRx and FrameParser: push_some gives the frames and counters of push byte by byte") {
    for (const bool escaped : {false, true}) {
        for (uint32_t seed = 1; seed <= 30; ++seed) {
            const Bytes s = api_stream(seed, 80, escaped);
            XbeeRx a, b;
            a.set_escaped(escaped);
            b.set_escaped(escaped);
            RxLog la, lb;
            for (uint8_t c : s) {
                if (!a.push(c)) continue;
                do {
                    la.rf.emplace_back(a.data(), a.data() + a.len());
                    la.bytewise(la.rf.back());
                } while (a.next());
            }
            in_runs(s, seed * 13u, seed % 2 ? 48 : 400, [&](const uint8_t* d, size_t n) {
                for (size_t used = 0; used < n;) {
                    size_t k = 0;
                    const bool got = b.push_some(d + used, n - used, &k);
                    REQUIRE(k >= 1);
                    used += k;
                    if (!got) continue;
                    do {
                        lb.rf.emplace_back(b.data(), b.data() + b.len());
                        lb.runs(lb.rf.back());
                    } while (b.next());
                }
            });
            REQUIRE(la.rf.size() > 10);
            REQUIRE(la.frames.size() > 5);
            CHECK(la.rf == lb.rf);
            CHECK(la.frames == lb.frames);
            CHECK(a.bad_frames() == b.bad_frames());
            CHECK(a.tx_status_ok() == b.tx_status_ok());
            CHECK(a.tx_status_failed() == b.tx_status_failed());
            CHECK(la.parser.frames() == lb.parser.frames());
            CHECK(la.parser.crc_failures() == lb.parser.crc_failures());
            CHECK(la.parser.bytes_discarded() == lb.parser.bytes_discarded());
            CHECK(la.parser.seq_gaps() == lb.parser.seq_gaps());
        }
    }
}
