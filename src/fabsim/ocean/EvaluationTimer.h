/// @brief CPU time spent evaluating oceans: maps, inversions, FFTs (issue #8's `ocean` share).
///
/// The ocean is evaluated inside the FAB stages' parallel loops (shapes, bands, boundary
/// velocities, the material set update), a point or a span at a time, so its time is not one
/// stage's: each entry point of the wave FABs (ocean/WaveFab.h) holds an `EvaluationTimer`, and
/// the outermost one on a thread adds its wall time to a process-wide sum. The sum is CPU
/// seconds over all threads; the run's stats divide it by the worker count
/// (`stage_seconds.ocean`, docs/scene-format.md). Sampled: one outermost call in 16 per thread reads
/// the clock and counts 16 times (timing every call, two clock reads and a shared atomic add of
/// ~50 ns against an inversion's few hundred, was 5-13% of a JONSWAP window's run). The rare
/// expensive parts inside (a spectrum's FFTs at a new time, the wait for another thread's) hold
/// an `ExactEvaluationTimer`: counted once each, every time, and left out of the sample.
#pragma once

#include <chrono>
#include <cstdint>

namespace fabsim::ocean {

/// CPU seconds all threads have spent in timed ocean evaluations since the process started.
double evaluationSeconds();

/// Evaluations in this scope on this thread are not counted: the outputs' samples of FAB
/// shapes (written on the output thread while the next frame simulates) are not the step's.
class UncountedScope {
public:
    UncountedScope();
    ~UncountedScope();
    UncountedScope(const UncountedScope&) = delete;
    UncountedScope& operator=(const UncountedScope&) = delete;
};

class EvaluationTimer {
public:
    EvaluationTimer();
    ~EvaluationTimer();
    EvaluationTimer(const EvaluationTimer&) = delete;
    EvaluationTimer& operator=(const EvaluationTimer&) = delete;

private:
    bool mOutermost;
    int64_t mExactBefore = 0; ///< the thread's exact nanoseconds when this timer started
    std::chrono::steady_clock::time_point mStart;
};

/// A rare, expensive part of an evaluation, timed on every call inside a counted
/// `EvaluationTimer` and taken out of that timer's sample.
class ExactEvaluationTimer {
public:
    ExactEvaluationTimer();
    ~ExactEvaluationTimer();
    ExactEvaluationTimer(const ExactEvaluationTimer&) = delete;
    ExactEvaluationTimer& operator=(const ExactEvaluationTimer&) = delete;

private:
    bool mCounted;
    std::chrono::steady_clock::time_point mStart;
};

} // namespace fabsim::ocean
