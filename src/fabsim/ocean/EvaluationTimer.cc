/// @brief The process-wide ocean evaluation time.
#include "fabsim/ocean/EvaluationTimer.h"

#include <atomic>
#include <cstdint>

namespace fabsim::ocean {

namespace {
std::atomic<int64_t> gNanoseconds{0};
thread_local int tDepth = 0;     ///< timers open on this thread: only the outermost records
thread_local int tUncounted = 0; ///< UncountedScopes open on this thread
} // namespace

UncountedScope::UncountedScope() { ++tUncounted; }
UncountedScope::~UncountedScope() { --tUncounted; }

double evaluationSeconds() { return 1e-9 * double(gNanoseconds.load(std::memory_order_relaxed)); }

EvaluationTimer::EvaluationTimer() : mOutermost(tDepth++ == 0 && tUncounted == 0)
{
    if (mOutermost) mStart = std::chrono::steady_clock::now();
}

EvaluationTimer::~EvaluationTimer()
{
    --tDepth;
    if (!mOutermost) return;
    const auto elapsed = std::chrono::steady_clock::now() - mStart;
    gNanoseconds.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(elapsed).count(),
                           std::memory_order_relaxed);
}

} // namespace fabsim::ocean
