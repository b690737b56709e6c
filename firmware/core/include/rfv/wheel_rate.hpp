// Wheel-rate estimator from encoder edge timing (the "M/T" method) with a first-order lag
// compensation.
//
// The plain estimate (count difference over one 2 ms period) has a quantisation error of up to
// one count per period: with 4096 counts/rev that is 0.77 rad/s peak, and the paper found
// numerically differentiated encoder data too noisy for yF_dot. Here the board's capture unit
// gives, at every tick, the counter value latched at the most recent encoder edge and the time of
// that edge (rfv_edge_capture). Two such pairs are exact samples of the position, so
//   rate = (c_n - c_j) / (t_n - t_j)
// has no quantisation error at all; only the timestamp resolution (74 ns on the NUCLEO capture timers) remains.
// The window [t_j, t_n] is the shortest one ending at the newest edge that spans at least half a
// period (so one period at speed, longer at low speed, at most rate_window_max_us). The history
// holds the capture pair of each tick that saw a new edge. The rate over
// the window belongs to its midpoint m_n; the estimate at the tick time is extrapolated linearly
// from the last two window rates (r_n + (r_n - r_{n-1}) (now - m_n) / (m_n - m_{n-1})), which
// removes the half-window delay that the plain difference has.
// Reversals: the counter reads c right after the shaft crosses transition c moving up, and c - 1
// after crossing the same transition moving down. Each pair is therefore stored as a position
// (count, +1 when the counter's change over that tick was downward, +1/2 +- 1/2 when the
// direction is unknown: the first pair, or a counter back where it was; such a pair takes the
// direction of the next edge if the counter then moved 2 counts or more that way), kept across
// reversals.
// With exact positions a window may span a reversal: for a constant acceleration its mean rate
// is still exactly the rate at its midpoint, so an edge down and an edge up at the same
// transition read as rate 0 at their midpoint (not +-1 count over the interval).
// Between edges (tau = time since the newest edge): the wheel stayed within the count it entered
// (every count change captured), so its displacement since the edge is in [0, 1] counts moving
// up, [-1, 0] moving down ([-step, step] with sparser captures, and at least the counter's change
// - 1). With constant acceleration the rate now is the mean since the edge plus slope tau / 2,
// so the extrapolation may go through zero (a wheel rocking within one count turns without an
// edge) while the displacement it implies stays within those bounds; slightly outside, the
// rate is bounded with the slope; more than kModelSlack outside, the model is wrong (e.g. the
// wheel stopped instead of turning), the slope is dropped and the rate is bounded by the mean
// alone. Without a slope the rate is 0 after rate_window_max_us without an edge, with one after
// kTurnWindows times that.
// Edge times and the tick time are one clock (ns since boot mod 2^32 and us since boot); an edge
// stamped after the tick's whole microsecond has a negative age, taken as 0.
// Without captures (edges == nullptr) the estimator is the plain difference.
#pragma once

#include <cstdint>

#include "rfv/core_c_api.h"

namespace rfv {

class WheelRateEstimator {
public:
    void configure(uint32_t period_us, uint32_t window_max_us);
    void reset();
    // now_us: tick time; position: counter position at the tick [counts] (EncoderChannel::counts);
    // raw_count: the 32-bit counter at the tick (same counter as edge->count); edge: the capture
    // pair of this wheel, or nullptr. Returns the rate [counts/s] (raw sign).
    double update(uint64_t now_us, int64_t position, uint32_t raw_count, const rfv_edge_capture* edge);
    double rate() const { return rate_; }
    // The position was set to `position` without a motion (ZERO_ENCODERS): the plain
    // difference goes on from there instead of reading the jump as a rate.
    void rebase(int64_t position);

private:
    struct Pair {
        int64_t x2;    // edge position, unwrapped [half counts] (2 count, +2 moving down, +1 unknown)
        int64_t t_ns;  // edge time [ns since boot]
        uint32_t raw;  // the counter value latched at the edge
        int8_t dir;    // direction of the edge (+1 up, -1 down, 0 unknown)
    };
    static constexpr int kHist = 16;
    // With a slope, the longest time without an edge (a turn within one count) before the rate
    // is 0, in rate_window_max_us: 4 x 40 ms covers a turn at 200 counts/s^2.
    static constexpr int kTurnWindows = 4;
    // How far [counts] the constant-acceleration model may pass the bounds of the count the
    // wheel is in before it is dropped (it is only a model between edges).
    static constexpr double kModelSlack = 0.25;
    // How far [ns] an edge stamp may lie after the tick time and still be that tick's edge
    // (its age is then 0): the tick reads its time first and the captures a few microseconds
    // later; 1 ms is far from both that and the 4.29 s wrap of a real age.
    static constexpr uint32_t kMaxLeadNs = 1000000;

    double plain(uint64_t now_us, int64_t position);
    // The three phases of update() with captures:
    // 1. the capture pair of this tick into the history (true if it is a new edge);
    bool record_edge(int64_t now_ns, uint32_t raw_count, const rfv_edge_capture& edge);
    // 2. at a new edge, the rate over the window ending at it and the slope between windows;
    void update_window();
    // 3. the window rate extrapolated to now, bounded by the count the wheel is in [counts/s].
    double extrapolate(int64_t now_ns, uint32_t raw_count);
    // Edge time [ns since boot] from the tick time and the capture's ns stamp (age >= 0).
    static int64_t edge_time_ns(int64_t now_ns, const rfv_edge_capture& edge);

    uint32_t period_us_ = 2000;
    uint32_t window_max_us_ = 40000;
    // plain difference state
    bool have_pos_ = false;
    int64_t last_pos_ = 0;
    uint64_t last_us_ = 0;
    // edge state
    bool have_raw_ = false;
    rfv_edge_capture last_raw_{};
    int64_t c_unwrapped_ = 0;
    Pair hist_[kHist] = {};
    int n_ = 0;  // valid entries, newest at hist_[n_ - 1]
    bool have_window_ = false;
    double r_win_ = 0, m_win_ = 0;    // newest window rate and midpoint
    double slope_ = 0;                // [counts/s^2]
    uint32_t step_ = 1;               // counts per captured edge (from the last two edges)
    bool have_raw_count_ = false;
    uint32_t last_raw_count_ = 0;     // counter at the previous tick
    double rate_ = 0;
};

}  // namespace rfv
