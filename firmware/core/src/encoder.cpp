#include "rfv/encoder.hpp"

#include "rfv/exact_double.hpp"

namespace rfv {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;
}

void EncoderChannel::configure(int8_t dir, uint32_t counts_per_rev, uint32_t max_step) {
    dir_ = dir;
    counts_per_rev_ = counts_per_rev;
    max_step_ = max_step;
    init_ = false;
    counts_ = 0;
    glitch_ = false;
}

void EncoderChannel::reset(uint32_t raw) {
    last_raw_ = raw;
    counts_ = 0;
    init_ = true;
    glitch_ = false;
}

int32_t EncoderChannel::update(uint32_t raw) {
    if (!init_) {
        reset(raw);
        return 0;
    }
    // Wrapped difference of a 32-bit counter: correct for any |step| < 2^31.
    const int32_t step = static_cast<int32_t>(raw - last_raw_);
    last_raw_ = raw;
    const uint32_t mag = step < 0 ? static_cast<uint32_t>(-(int64_t)step) : static_cast<uint32_t>(step);
    glitch_ = mag > max_step_;
    // The counter is the truth for position even across a glitch; the glitch only flags the
    // period and restarts the rate estimate.
    counts_ += step;
    return step;
}

double EncoderChannel::angle() const {
    return double(dir_) * exact_double(counts_) * kTwoPi / double(counts_per_rev_);
}

double EncoderChannel::rate_from_counts(double counts_per_s) const {
    return double(dir_) * counts_per_s * kTwoPi / double(counts_per_rev_);
}

}  // namespace rfv
