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

/// The estimate over the wall time of `calls` timed calls, the n-th costing cost(n) units and
/// holding an exact part of exact(n) units.
template <typename Cost, typename Exact>
double oneRound(int calls, Cost cost, Exact exact)
{
    const double before = ocean::evaluationSeconds();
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
    return (ocean::evaluationSeconds() - before) / truth;
}

/// The median of 5 rounds: a thread descheduled inside a sampled call counts 16 times, and the
/// machine is shared.
template <typename Cost, typename Exact>
double estimateOverTruth(int calls, Cost cost, Exact exact)
{
    std::vector<double> ratios;
    for (int round = 0; round < 5; ++round) ratios.push_back(oneRound(calls, cost, exact));
    std::sort(ratios.begin(), ratios.end());
    std::printf("  estimate / wall: median %.3f (%.3f .. %.3f)\n", ratios[2], ratios.front(), ratios.back());
    return ratios[2];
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
