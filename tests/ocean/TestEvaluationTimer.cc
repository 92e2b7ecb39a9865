/// @brief The ocean's share of the step (`stage_seconds.ocean`) is a sample: one outermost
/// evaluation in 16, drawn at random, counted 16 times, with the rare expensive parts counted
/// exactly. The estimate must match the time the evaluations take, also when their costs come
/// in a regular pattern (the FAB bands query a tile's centre, then blocks of 8 points).
#include "fabsim/ocean/EvaluationTimer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>
#include <vector>

using namespace fabsim;

namespace {

volatile double gSink = 0.0;

/// About half a microsecond of arithmetic per unit.
void work(int units)
{
    double s = 0.0;
    for (int n = 0; n < units * 60; ++n) s += std::sin(n * 1e-3);
    gSink = gSink + s;
}

/// A round: the estimate over the wall time of `calls` timed calls, the n-th costing cost(n)
/// units and holding an exact part of exact(n) units, and whether the thread ran the whole
/// round (its CPU time within 2% of the wall time).
struct Round {
    double ratio = 0.0;
    bool ran = false;
};

double threadSeconds()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

template <typename Cost, typename Exact>
Round oneRound(int calls, Cost cost, Exact exact)
{
    const double before = ocean::evaluationSeconds(), cpuBefore = threadSeconds();
    const auto start = std::chrono::steady_clock::now();
    for (int n = 0; n < calls; ++n) {
        const ocean::EvaluationTimer timer;
        work(cost(n));
        if (const int e = exact(n); e > 0) {
            const ocean::ExactEvaluationTimer inner;
            work(e);
        }
    }
    const double truth = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return {(ocean::evaluationSeconds() - before) / truth, threadSeconds() - cpuBefore > 0.98 * truth};
}

/// The median of 5 rounds the thread ran whole, or nothing when 40 rounds gave fewer. A thread
/// descheduled inside a sampled call counts the pause 16 times, and a round is about 10 ms: one
/// pause of a few ms spoils it (a local `ctest -j 2` in a noisy spell once read a median of
/// 2.08x over 5 rounds, 0.48-4.59x). A pause in one of the 15 unsampled calls of 16 is never
/// counted, so disturbed rounds read about the thread's share of a core, below 1 (0.52-0.77
/// with three busy loops on two cores): their median says nothing about the estimator.
template <typename Cost, typename Exact>
std::optional<double> estimateOverTruth(int calls, Cost cost, Exact exact)
{
    std::vector<double> whole;
    int rounds = 0;
    for (; rounds < 40 && whole.size() < 5; ++rounds)
        if (const Round r = oneRound(calls, cost, exact); r.ran) whole.push_back(r.ratio);
    if (whole.size() < 5) {
        std::printf("  %zu of %d rounds ran undisturbed\n", whole.size(), rounds);
        return std::nullopt;
    }
    std::sort(whole.begin(), whole.end());
    std::printf("  estimate / wall: median %.3f (%.3f .. %.3f) of 5 undisturbed rounds in %d\n", whole[2], whole.front(),
                whole.back(), rounds);
    return whole[2];
}

} // namespace

TEST(EvaluationTimer, TheSampledSumEstimatesTheEvaluationsTime)
{
    // Within 25%: wide enough for a shared machine's descheduling, narrow enough to fail each
    // wrong design below (a fixed every-16th sample: 6.4x or 0.64x; the exact part also
    // sampled: 1.44x).
    const auto none = [](int) { return 0; };
    // Uniform calls.
    const std::optional<double> uniform = estimateOverTruth(20000, [](int) { return 1; }, none);
    // Every 16th call ten times dearer (the bands' blocks come in such patterns).
    const std::optional<double> patterned = estimateOverTruth(20000, [](int n) { return n % 16 == 0 ? 10 : 1; }, none);
    // A rare expensive part (a spectrum's FFTs at a new time) in one call of 500: counted once.
    const std::optional<double> rare =
        estimateOverTruth(20000, [](int) { return 1; }, [](int n) { return n % 500 == 0 ? 400 : 0; });
    if (!uniform || !patterned || !rare)
        GTEST_SKIP() << "the machine was too busy to time: fewer than 5 of 40 rounds ran undisturbed";
    EXPECT_NEAR(*uniform, 1.0, 0.25);
    EXPECT_NEAR(*patterned, 1.0, 0.25);
    EXPECT_NEAR(*rare, 1.0, 0.25);
}

TEST(EvaluationTimer, NothingIsCountedOutsideATimerNorInAnUncountedScope)
{
    const double before = ocean::evaluationSeconds();
    {
        const ocean::ExactEvaluationTimer alone;
        work(200);
    }
    {
        const ocean::UncountedScope uncounted;
        for (int n = 0; n < 200; ++n) {
            const ocean::EvaluationTimer timer;
            work(1);
        }
    }
    EXPECT_EQ(ocean::evaluationSeconds(), before);
}
