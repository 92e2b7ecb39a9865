/// @brief The process-wide ocean evaluation time.
#include "fabsim/ocean/EvaluationTimer.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>

namespace fabsim::ocean {

namespace {
std::atomic<int64_t> gNanoseconds{0};
thread_local int tDepth = 0;     ///< timers open on this thread: only the outermost records
thread_local int tUncounted = 0; ///< UncountedScopes open on this thread
std::atomic<uint32_t> gThreads{0};
/// xorshift32 state, seeded per thread (Weyl sequence, never 0): which outermost calls are timed.
/// (core/Random.h's counter hash of the call count read the JONSWAP window's ocean 11% above
/// timing every call; this stream agrees with it within 4%, bench/RESULTS.md issue #8.)
thread_local uint32_t tDraw = 0x9e3779b9u * (gThreads.fetch_add(1, std::memory_order_relaxed) + 1) | 1u;
thread_local int64_t tExactNanoseconds = 0; ///< ExactEvaluationTimers' time on this thread
/// One outermost call in this many is timed, and counts this many times: two clock reads and an
/// atomic add per call were 5-13% of a JONSWAP window's run (bench/RESULTS.md, issue #8). Drawn
/// at random, not every 16th: the band's queries come in regular blocks, whose first point
/// differs from the rest.
constexpr uint32_t kSampleEvery = 16;

bool drawSample()
{
    tDraw ^= tDraw << 13;
    tDraw ^= tDraw >> 17;
    tDraw ^= tDraw << 5;
    return (tDraw & (kSampleEvery - 1)) == 0;
}

using Clock = std::chrono::steady_clock;

int64_t nanosecondsSince(Clock::time_point start)
{
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
}

/// Nanoseconds a sampled timer reads of its own clock reads (the second read's cost and the
/// tail of the first), measured once: taken out, so the sample counts the evaluation alone. The
/// least of 2000 pairs: a thread descheduled during the measurement must not inflate it.
int64_t clockOverhead()
{
    static const int64_t overhead = [] {
        constexpr int kPairs = 2000;
        int64_t least = std::numeric_limits<int64_t>::max();
        for (int n = 0; n < kPairs; ++n) least = std::min(least, nanosecondsSince(Clock::now()));
        return least;
    }();
    return overhead;
}
} // namespace

UncountedScope::UncountedScope() { ++tUncounted; }
UncountedScope::~UncountedScope() { --tUncounted; }

double evaluationSeconds() { return 1e-9 * double(gNanoseconds.load(std::memory_order_relaxed)); }

EvaluationTimer::EvaluationTimer()
    : mOutermost(tDepth++ == 0 && tUncounted == 0 && drawSample())
{
    if (!mOutermost) return;
    clockOverhead(); // measured before the first sample, not inside it
    mExactBefore = tExactNanoseconds;
    mStart = Clock::now();
}

EvaluationTimer::~EvaluationTimer()
{
    --tDepth;
    if (!mOutermost) return;
    const int64_t elapsed = nanosecondsSince(mStart);
    // The exact parts are counted already; the clock's own cost is not the ocean's.
    const int64_t sampled = elapsed - (tExactNanoseconds - mExactBefore) - clockOverhead();
    gNanoseconds.fetch_add(kSampleEvery * std::max<int64_t>(sampled, 0), std::memory_order_relaxed);
}

ExactEvaluationTimer::ExactEvaluationTimer() : mCounted(tDepth > 0 && tUncounted == 0)
{
    if (mCounted) mStart = Clock::now();
}

ExactEvaluationTimer::~ExactEvaluationTimer()
{
    if (!mCounted) return;
    const int64_t elapsed = nanosecondsSince(mStart);
    tExactNanoseconds += elapsed;
    gNanoseconds.fetch_add(elapsed, std::memory_order_relaxed);
}

} // namespace fabsim::ocean
