// Decodes a plain frame stream with the C++ FrameParser, one byte at a time, and prints every
// frame as `Name,seq,field=value,...` (doubles with 17 significant digits, enums as integers),
// then `counts,frames=..,crc_failures=..,seq_gaps=..,bytes_discarded=..,restarts=..`. The tests feed it
// frames encoded by Python (commands above all) to prove the two implementations agree.
//
// usage: decode_frames [--to-board] FILE   (--to-board: accept host-to-board messages only;
//                                          exit 2 if FILE cannot be read)
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>

#include "rfv_batch.hpp"
#include "rfv_frame.hpp"

using namespace rfv::proto;

namespace {

template <class Msg>
void print(const FrameParser& p) {
    Msg m;
    if (!p.decode_as(&m)) return;
    std::printf("%s,%u", Msg::kName, static_cast<unsigned>(p.frame().seq));
    for_each_field(m, [](const char* name, auto value) {
        if constexpr (std::is_floating_point_v<decltype(value)>) {
            std::printf(",%s=%.17g", name, static_cast<double>(value));
        } else {
            std::printf(",%s=%lld", name, static_cast<long long>(value));
        }
    });
    std::printf("\n");
}

// A batch: its header line, then one `TelemetryBatch.sample,seq,index=..,time=..,field=..` line
// per sample (time: the wide board time in t_board units).
void print_batch(const FrameParser& p) {
    if (p.frame().msg_id != TelemetryBatch::kId) return;
    print<TelemetryBatch>(p);
    const unsigned seq = p.frame().seq;
    decode_batch<TelemetryBatchLayout>(
        p.frame().payload, p.frame().len, [seq](uint32_t index, uint32_t time, const Telemetry& t) {
            std::printf("TelemetryBatch.sample,%u,index=%lu,time=%lu", seq, static_cast<unsigned long>(index),
                        static_cast<unsigned long>(time));
            for_each_field(t, [](const char* name, auto value) {
                if constexpr (std::is_floating_point_v<decltype(value)>) {
                    std::printf(",%s=%.17g", name, static_cast<double>(value));
                } else {
                    std::printf(",%s=%lld", name, static_cast<long long>(value));
                }
            });
            std::printf("\n");
        });
}

}  // namespace

int main(int argc, char** argv) {
    const bool to_board = argc == 3 && std::string(argv[1]) == "--to-board";
    if (argc != 2 && !to_board) {
        std::fprintf(stderr, "usage: decode_frames [--to-board] FILE\n");
        return 2;
    }
    const char* path = argv[argc - 1];
    std::FILE* f = std::fopen(path, "rb");
    if (!f) {
        std::fprintf(stderr, "decode_frames: cannot open %s\n", path);
        return 2;
    }
    FrameParser p(to_board ? FrameParser::Accept::host_to_board : FrameParser::Accept::any);
    uint32_t bytes = 0, frame_bytes = 0;
    int c;
    while ((c = std::fgetc(f)) != EOF) {
        ++bytes;
        if (!p.push(static_cast<uint8_t>(c))) continue;
        do {
            frame_bytes += static_cast<uint32_t>(p.frame().len + kFrameOverhead);
            print<Telemetry>(p);
            print<Status>(p);
            print<Command>(p);
            print<Ack>(p);
            print<Config>(p);
            print_batch(p);
        } while (p.next());
    }
    std::fclose(f);
    std::printf("counts,frames=%u,crc_failures=%u,seq_gaps=%u,bytes_discarded=%u,restarts=%u\n", p.frames(),
                p.crc_failures(), p.seq_gaps(), bytes - frame_bytes, p.restarts());
    return 0;
}
