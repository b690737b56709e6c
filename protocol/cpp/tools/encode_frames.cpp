// Encodes frames with the C++ encoder from a text file, one frame per line:
//   Name seq field=value field=value ...   (every field of the message; values as C strtod
//                                           reads them: 17 significant digits, nan, inf)
// and writes the frames, concatenated, to OUT. The tests give it the values they give the
// Python encoder, to prove that both produce the same bytes.
//
// usage: encode_frames IN.txt OUT.bin    (exit 1 on a malformed line, 2 on usage or I/O errors)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "rfv_frame.hpp"

using namespace rfv::proto;

namespace {

template <class T>
void put(T& member, const char* text) {
    if constexpr (std::is_floating_point_v<T>) {
        member = std::strtod(text, nullptr);
    } else {
        member = static_cast<T>(std::strtoll(text, nullptr, 10));
    }
}

// Parses "field=value ..." into msg and appends its frame; false on an unknown or missing field.
template <class Msg>
bool encode_line(char* rest, uint8_t seq, std::vector<uint8_t>* out) {
    Msg msg;
    std::size_t fields = 0, total = 0;
    for_each_field_ref(msg, [&total](const char*, auto&) { ++total; });
    for (char* tok = std::strtok(rest, " \n"); tok != nullptr; tok = std::strtok(nullptr, " \n")) {
        char* eq = std::strchr(tok, '=');
        if (eq == nullptr) return false;
        *eq = '\0';
        bool found = false;
        for_each_field_ref(msg, [&](const char* name, auto& member) {
            if (std::strcmp(name, tok) == 0) {
                put(member, eq + 1);
                found = true;
            }
        });
        if (!found) return false;
        ++fields;
    }
    if (fields != total) return false;
    uint8_t buf[kMaxFrameSize];
    const std::size_t n = write_message(msg, seq, buf, sizeof buf);
    out->insert(out->end(), buf, buf + n);
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: encode_frames IN.txt OUT.bin\n");
        return 2;
    }
    std::FILE* in = std::fopen(argv[1], "r");
    if (!in) {
        std::fprintf(stderr, "encode_frames: cannot open %s\n", argv[1]);
        return 2;
    }
    std::vector<uint8_t> out;
    static char line[4096];
    int lineno = 0;
    while (std::fgets(line, sizeof line, in) != nullptr) {
        ++lineno;
        char name[32];
        unsigned seq = 0;
        int used = 0;
        if (std::sscanf(line, "%31s %u %n", name, &seq, &used) < 2) continue;
        char* rest = line + used;
        const uint8_t s = static_cast<uint8_t>(seq);
        bool ok = false;
        if (std::strcmp(name, Telemetry::kName) == 0)
            ok = encode_line<Telemetry>(rest, s, &out);
        else if (std::strcmp(name, Status::kName) == 0)
            ok = encode_line<Status>(rest, s, &out);
        else if (std::strcmp(name, Command::kName) == 0)
            ok = encode_line<Command>(rest, s, &out);
        else if (std::strcmp(name, Ack::kName) == 0)
            ok = encode_line<Ack>(rest, s, &out);
        else if (std::strcmp(name, Config::kName) == 0)
            ok = encode_line<Config>(rest, s, &out);
        if (!ok) {
            std::fprintf(stderr, "encode_frames: %s:%d: malformed line\n", argv[1], lineno);
            std::fclose(in);
            return 1;
        }
    }
    std::fclose(in);
    std::FILE* f = std::fopen(argv[2], "wb");
    if (!f || std::fwrite(out.data(), 1, out.size(), f) != out.size() || std::fclose(f) != 0) {
        std::fprintf(stderr, "encode_frames: cannot write %s\n", argv[2]);
        return 2;
    }
    return 0;
}
