/// @brief Thin TBB helpers shared by the stages.
///
/// Reductions use `parallel_deterministic_reduce` with a fixed grain, so sums do not depend on
/// the thread count or scheduling: the same scene gives the same numbers with 1 or N threads.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstddef>
#include <utility>

namespace fabsim {

/// Calls fn(n) for n in [begin, end) in parallel.
template <typename Fn>
void parallelFor(size_t begin, size_t end, Fn&& fn, size_t grain = 1024)
{
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, grain), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t n = r.begin(); n != r.end(); ++n) fn(n);
    });
}

/// Calls fn(k) for each z-layer k in [begin, end) in parallel (one task per layer or block of layers).
template <typename Fn>
void parallelForLayers(int begin, int end, Fn&& fn)
{
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 1), [&](const tbb::blocked_range<int>& r) {
        for (int k = r.begin(); k != r.end(); ++k) fn(k);
    });
}

/// Calls fn(k) for each z-layer k in [0, nz) in parallel.
template <typename Fn>
void parallelForLayers(int nz, Fn&& fn)
{
    parallelForLayers(0, nz, std::forward<Fn>(fn));
}

/// Deterministic parallel sum of fn(n) over [begin, end).
template <typename T, typename Fn>
T parallelSum(size_t begin, size_t end, Fn&& fn, size_t grain = 4096)
{
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<size_t>(begin, end, grain), T(0),
        [&](const tbb::blocked_range<size_t>& r, T acc) {
            for (size_t n = r.begin(); n != r.end(); ++n) acc += fn(n);
            return acc;
        },
        [](T a, T b) { return a + b; });
}

/// Parallel maximum of fn(n) over [begin, end) (order-independent, hence deterministic).
template <typename T, typename Fn>
T parallelMax(size_t begin, size_t end, T init, Fn&& fn, size_t grain = 4096)
{
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(begin, end, grain), init,
        [&](const tbb::blocked_range<size_t>& r, T acc) {
            for (size_t n = r.begin(); n != r.end(); ++n) acc = std::max(acc, T(fn(n)));
            return acc;
        },
        [](T a, T b) { return std::max(a, b); });
}

} // namespace fabsim
