/// @brief CPU time spent evaluating oceans: maps, inversions, FFTs (issue #8's `ocean` share).
///
/// The ocean is evaluated inside the FAB stages' parallel loops (shapes, bands, boundary
/// velocities, the material set update), a point or a span at a time, so its time is not one
/// stage's: each entry point of the wave FABs (ocean/WaveFab.h) holds an `EvaluationTimer`, and
/// the outermost one on a thread adds its wall time to a process-wide sum. The sum is CPU
/// seconds over all threads; the run's stats divide it by the worker count
/// (`stage_seconds.ocean`, docs/output.md). About 50 ns per timed call, against the ~2 us of
/// an inversion each timed call makes.
#pragma once

#include <chrono>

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
    std::chrono::steady_clock::time_point mStart;
};

} // namespace fabsim::ocean
