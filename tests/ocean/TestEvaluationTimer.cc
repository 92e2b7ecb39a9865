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
/// round (its CPU time within 5% of the wall time).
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
    return {(ocean::evaluationSeconds() - before) / truth, threadSeconds() - cpuBefore > 0.95 * truth};
}

/// The median of 5 rounds the thread ran whole. A thread descheduled inside a sampled call
/// counts the pause 16 times, and a round is about 10 ms: one pause of a few ms spoils it (a
/// local `ctest -j 2` in a noisy spell once read a median of 2.08x over 5 rounds, 0.48-4.59x).
/// That is the machine, not the estimator this test is about, so such rounds are drawn again
/// (at most 40 rounds; with fewer than 5 whole ones the median takes every round).
template <typename Cost, typename Exact>
double estimateOverTruth(int calls, Cost cost, Exact exact)
{
    std::vector<double> whole, all;
    for (int round = 0; round < 40 && whole.size() < 5; ++round) {
        const Round r = oneRound(calls, cost, exact);
        all.push_back(r.ratio);
        if (r.ran) whole.push_back(r.ratio);
    }
    std::vector<double>& ratios = whole.size() >= 5 ? whole : all;
    std::sort(ratios.begin(), ratios.end());
    const double median = ratios[ratios.size() / 2];
    std::printf("  estimate / wall: median %.3f (%.3f .. %.3f) of %zu rounds, %zu run whole\n", median, ratios.front(),
                ratios.back(), all.size(), whole.size());
    return median;
}

} // namespace

TEST(EvaluationTimer, TheSampledSumEstimatesTheEvaluationsTime)
{
    // Within 25%: wide enough for a shared machine's descheduling, narrow enough to fail each
    // wrong design below (a fixed every-16th sample: 6.4x or 0.64x; the exact part also
    // sampled: 1.44x).
    const auto none = [](int) { return 0; };
    // Uniform calls.
    EXPECT_NEAR(estimateOverTruth(20000, [](int) { return 1; }, none), 1.0, 0.25);
    // Every 16th call ten times dearer (the bands' blocks come in such patterns).
    EXPECT_NEAR(estimateOverTruth(20000, [](int n) { return n % 16 == 0 ? 10 : 1; }, none), 1.0, 0.25);
    // A rare expensive part (a spectrum's FFTs at a new time) in one call of 500: counted once.
    EXPECT_NEAR(estimateOverTruth(20000, [](int) { return 1; }, [](int n) { return n % 500 == 0 ? 400 : 0; }), 1.0,
                0.25);
    // Nothing is counted outside a timer, nor inside an UncountedScope.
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
