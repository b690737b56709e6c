#include "rfv/wheel_rate.hpp"

#include "rfv/exact_double.hpp"

namespace rfv {

void WheelRateEstimator::configure(uint32_t period_us, uint32_t window_max_us) {
    period_us_ = period_us;
    window_max_us_ = window_max_us;
    reset();
}

void WheelRateEstimator::reset() {
    have_pos_ = false;
    have_raw_ = false;
    n_ = 0;
    have_window_ = false;
    slope_ = 0;
    step_ = 1;
    rate_ = 0;
    have_raw_count_ = false;
}

double WheelRateEstimator::plain(uint64_t now_us, int64_t position) {
    double r = 0;
    if (have_pos_ && now_us > last_us_)
        r = exact_double(position - last_pos_) / (exact_double(now_us - last_us_) * 1e-6);
    have_pos_ = true;
    last_pos_ = position;
    last_us_ = now_us;
    return r;
}

void WheelRateEstimator::rebase(int64_t position) {
    if (have_pos_) last_pos_ = position;
}

int64_t WheelRateEstimator::edge_time_ns(int64_t now_ns, const rfv_edge_capture& edge) {
    // Age of the edge at the tick. The tick time is whole microseconds while edges are stamped
    // to the nanosecond on the same clock, so an edge in the tick's last microsecond (or one
    // stamped by a higher-priority interrupt while the tick was being read) is "after" now: a
    // negative age, taken as 0 (the edge is at the tick). An unsigned age within kMaxLeadNs of
    // 2^32 is such a negative age; any other is a real age (< 4.29 s).
    uint32_t age = uint32_t(now_ns) - edge.time_ns;
    if (age > 0xFFFFFFFFu - kMaxLeadNs) age = 0;
    return now_ns - int64_t(age);
}

bool WheelRateEstimator::record_edge(int64_t now_ns, uint32_t raw_count, const rfv_edge_capture& edge) {
    // Direction of the counter's change over this tick: the direction of the newest edge when
    // this tick captured one (0: the counter came back to where it was, direction unknown).
    // A counter that did not move over this tick while a new pair arrived: the edge came just
    // before the previous tick's read of the counter and its interrupt ran after it (the pair
    // is a tick late); its direction is that of the step from the previous pair's count.
    int dir = 0;
    if (have_raw_count_) {
        int32_t d = int32_t(raw_count - last_raw_count_);
        if (d == 0 && have_raw_ && (edge.count != last_raw_.count || edge.time_ns != last_raw_.time_ns))
            d = int32_t(edge.count - last_raw_.count);
        dir = d > 0 ? 1 : (d < 0 ? -1 : 0);
    }
    have_raw_count_ = true;
    last_raw_count_ = raw_count;
    if (!have_raw_) {
        have_raw_ = true;
        last_raw_ = edge;
        c_unwrapped_ = 0;
        // The first pair: its direction is unknown, so its position is c + 1/2 +- 1/2.
        hist_[0] = Pair{1, edge_time_ns(now_ns, edge), edge.count, 0};
        n_ = 1;
        return false;
    }
    if (edge.count == last_raw_.count && edge.time_ns == last_raw_.time_ns) return false;
    c_unwrapped_ += int32_t(edge.count - last_raw_.count);
    last_raw_ = edge;
    // Position of the edge [half counts]: the shaft crossed the transition at c moving up and
    // at c + 1 moving down (the counter reads c right after a downward crossing of c + 1).
    // With the direction unknown (the counter came back to where it was within the tick):
    // c + 1/2 +- 1/2.
    const int64_t x2 = 2 * c_unwrapped_ + (dir < 0 ? 2 : (dir == 0 ? 1 : 0));
    const Pair p{x2, edge_time_ns(now_ns, edge), edge.count, int8_t(dir)};
    // A pair of unknown direction followed by a move of 2 counts or more in one direction:
    // it was an edge in that direction (else the wheel reversed twice within 2 counts).
    if (dir != 0 && n_ > 0 && hist_[n_ - 1].dir == 0) {
        Pair& q = hist_[n_ - 1];
        const int64_t qc = (q.x2 - 1) / 2;  // its count (x2 = 2 c + 1)
        const int64_t moved = c_unwrapped_ - qc;
        if ((dir > 0 && moved >= 2) || (dir < 0 && moved <= -2)) {
            q.x2 = 2 * qc + (dir < 0 ? 2 : 0);
            q.dir = int8_t(dir);
        }
    }
    if (n_ == kHist) {
        for (int i = 1; i < kHist; ++i) hist_[i - 1] = hist_[i];
        --n_;
    }
    hist_[n_++] = p;
    return true;
}

void WheelRateEstimator::update_window() {
    const Pair& newest = hist_[n_ - 1];
    const int64_t d1 = newest.x2 - hist_[n_ - 2].x2;
    const uint32_t s = uint32_t(((d1 < 0 ? -d1 : d1) + 1) / 2);  // [counts], rounded up
    if (s > 0) step_ = s;
    // Shortest window of at least half a period ending at the newest edge. The pairs are
    // exact positions in either direction, so a window may span a reversal: its mean rate is
    // still the rate at its midpoint for a constant acceleration.
    const int64_t window_max_ns = int64_t(window_max_us_) * 1000;
    const int64_t min_ns = int64_t(period_us_) * 500;
    int j = n_ - 2;
    while (j > 0 && newest.t_ns - hist_[j].t_ns < min_ns &&
           newest.t_ns - hist_[j - 1].t_ns <= window_max_ns) {
        --j;
    }
    const int64_t dt = newest.t_ns - hist_[j].t_ns;
    if (dt <= 0) return;
    const double r = 0.5 * exact_double(newest.x2 - hist_[j].x2) / (exact_double(dt) * 1e-9);
    const double m = (exact_double(newest.t_ns) + exact_double(hist_[j].t_ns)) * 0.5e-9;
    // Slope from the previous window; needs midpoints apart by a quarter period at least.
    if (have_window_ && m - m_win_ > 0.25e-6 * period_us_) {
        slope_ = (r - r_win_) / (m - m_win_);
    } else {
        slope_ = 0;
    }
    r_win_ = r;
    m_win_ = m;
    have_window_ = true;
}

double WheelRateEstimator::extrapolate(int64_t now_ns, uint32_t raw_count) {
    const Pair& newest = hist_[n_ - 1];
    const int64_t window_max_ns = int64_t(window_max_us_) * 1000;
    const int64_t since_ns = now_ns - newest.t_ns;
    // No edge for tau = since seconds. Without a slope the rate is 0 after window_max; with one
    // (a wheel turning within one count takes long without an edge) after twice that.
    if (since_ns > (slope_ == 0 ? window_max_ns : kTurnWindows * window_max_ns)) {
        have_window_ = false;
        slope_ = 0;
        return 0;
    }
    // Extrapolate the last window rate from its midpoint to now (first order, at most two window
    // lengths ahead), through zero if need be: a wheel rocking within one count turns without
    // an edge.
    double horizon = exact_double(now_ns) * 1e-9 - m_win_;
    const double max_h = kTurnWindows * exact_double(window_max_ns) * 1e-9;
    if (horizon > max_h) horizon = max_h;
    double r = r_win_ + slope_ * horizon;
    if (since_ns <= 0) return r;
    // Since the newest edge the wheel stayed between two edges: its mean rate over those tau
    // seconds is within [lo, hi] / tau. Every count change captured (step 1): it stayed in
    // the count it entered, [0, 1] counts beyond the edge moving up, [-1, 0] moving down.
    // Otherwise less than one step either way. The counter bounds it too: it moved |dc|
    // counts (+-1) since the edge.
    const double tau = exact_double(since_ns) * 1e-9;
    double lo = -double(step_), hi = double(step_);
    if (step_ == 1 && newest.dir > 0) lo = 0;
    if (step_ == 1 && newest.dir < 0) hi = 0;
    const int32_t dc = int32_t(raw_count - newest.raw);
    const int32_t mag = dc < 0 ? -dc : dc;
    if (mag >= 2 && dc > 0 && lo < mag - 1) lo = mag - 1;
    if (mag >= 2 && dc < 0 && hi > 1 - mag) hi = 1 - mag;
    // With constant acceleration (the slope) the rate now is the mean plus slope * tau / 2:
    // the model's displacement since the edge, (r - slope tau / 2) tau, must be within
    // [lo, hi]. Slightly outside (an edge is due), the rate is bounded with the slope; more
    // than kModelSlack counts outside, the model is wrong (e.g. the wheel stopped instead of
    // turning): the slope is dropped and the rate bounded by the mean alone.
    const double shift = slope_ * tau * 0.5;
    const double disp = (r - shift) * tau;
    if (disp < lo - kModelSlack || disp > hi + kModelSlack) {
        slope_ = 0;
        r = r_win_;
        if (r < lo / tau) r = lo / tau;
        if (r > hi / tau) r = hi / tau;
    } else if (disp < lo) {
        r = lo / tau + shift;
    } else if (disp > hi) {
        r = hi / tau + shift;
    }
    return r;
}

double WheelRateEstimator::update(uint64_t now_us, int64_t position, uint32_t raw_count,
                                  const rfv_edge_capture* edge) {
    const double r_plain = plain(now_us, position);
    if (edge == nullptr) {
        rate_ = r_plain;
        return rate_;
    }
    const int64_t now_ns = int64_t(now_us) * 1000;
    const bool first = !have_raw_;
    // 1. the capture pair: a new edge goes into the history as an exact position
    const bool new_edge = record_edge(now_ns, raw_count, *edge);
    if (first) {
        rate_ = 0;
        return rate_;
    }
    // 2. at a new edge: the window rate ending at it and the slope from the previous window
    if (new_edge && n_ >= 2) update_window();
    if (!have_window_) {
        rate_ = r_plain;
        return rate_;
    }
    // 3. between edges: the window rate extrapolated to now, bounded by the count the wheel is in
    rate_ = extrapolate(now_ns, raw_count);
    return rate_;
}

}  // namespace rfv
