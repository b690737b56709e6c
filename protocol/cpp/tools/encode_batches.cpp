// Encodes TelemetryBatch frames with the C++ BatchEncoder from a text file, one command a line:
//   budget B                              frame bytes a batch may take (set_budget)
//   sample INDEX K field=value ...        add a Telemetry sample (every field; values as C
//                                         strtod reads them) with sample index INDEX and
//                                         decimation K; when add() refuses, the batch is
//                                         finished and the sample added to a new one
//   end                                   finish the pending batch
// Frames get sequence numbers 0, 1, 2, ... and are written, concatenated, to OUT. The tests give
// the same commands to host/rfv/protocol/batch.py to prove both encoders write the same bytes.
//
// usage: encode_batches IN.txt OUT.bin   (exit 1 on a malformed line, 2 on usage or I/O errors)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "rfv_batch.hpp"

using namespace rfv::proto;

namespace {

bool parse_sample(char* rest, Telemetry* t) {
    std::size_t fields = 0, total = 0;
    for_each_field_ref(*t, [&total](const char*, auto&) { ++total; });
    for (char* tok = std::strtok(rest, " \n"); tok != nullptr; tok = std::strtok(nullptr, " \n")) {
        char* eq = std::strchr(tok, '=');
        if (eq == nullptr) return false;
        *eq = '\0';
        bool found = false;
        for_each_field_ref(*t, [&](const char* name, auto& member) {
            if (std::strcmp(name, tok) == 0) {
                using T = std::remove_reference_t<decltype(member)>;
                if constexpr (std::is_floating_point_v<T>) {
                    member = std::strtod(eq + 1, nullptr);
                } else {
                    member = static_cast<T>(std::strtoll(eq + 1, nullptr, 10));
                }
                found = true;
            }
        });
        if (!found) return false;
        ++fields;
    }
    return fields == total;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: encode_batches IN.txt OUT.bin\n");
        return 2;
    }
    std::FILE* in = std::fopen(argv[1], "r");
    if (!in) {
        std::fprintf(stderr, "encode_batches: cannot open %s\n", argv[1]);
        return 2;
    }
    std::vector<uint8_t> out;
    TelemetryBatchEncoder enc;
    uint8_t seq = 0;
    uint8_t buf[TelemetryBatchEncoder::kMaxFrameSize];
    auto finish = [&]() {
        const std::size_t n = enc.finish(seq, buf, sizeof buf);
        if (n > 0) {
            out.insert(out.end(), buf, buf + n);
            ++seq;
        }
    };
    static char line[4096];
    int lineno = 0;
    bool ok = true;
    while (ok && std::fgets(line, sizeof line, in) != nullptr) {
        ++lineno;
        char cmd[16];
        int used = 0;
        if (std::sscanf(line, "%15s %n", cmd, &used) < 1) continue;
        if (std::strcmp(cmd, "budget") == 0) {
            enc.set_budget(static_cast<std::size_t>(std::strtoul(line + used, nullptr, 10)));
        } else if (std::strcmp(cmd, "end") == 0) {
            finish();
        } else if (std::strcmp(cmd, "sample") == 0) {
            unsigned long index = 0, k = 0;
            int more = 0;
            Telemetry t;
            ok = std::sscanf(line + used, "%lu %lu %n", &index, &k, &more) == 2 &&
                 parse_sample(line + used + more, &t);
            const auto idx = static_cast<uint32_t>(index);
            const auto dec = static_cast<uint8_t>(k);
            if (ok && !enc.add(t, idx, dec)) {
                finish();
                ok = enc.add(t, idx, dec);
            }
        } else {
            ok = false;
        }
    }
    std::fclose(in);
    if (!ok) {
        std::fprintf(stderr, "encode_batches: %s:%d: malformed line\n", argv[1], lineno);
        return 1;
    }
    std::FILE* f = std::fopen(argv[2], "wb");
    if (!f || std::fwrite(out.data(), 1, out.size(), f) != out.size() || std::fclose(f) != 0) {
        std::fprintf(stderr, "encode_batches: cannot write %s\n", argv[2]);
        return 2;
    }
    return 0;
}
