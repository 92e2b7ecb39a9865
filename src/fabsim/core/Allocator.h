/// @brief Process-wide allocator settings for a time-stepping simulation.
#pragma once

#include <cstddef>
#include <vector>

namespace fabsim {

/// Keeps the step's large temporaries in the process instead of mapping them afresh each step.
///
/// Stages allocate and free grid- and particle-sized scratch every step. glibc serves blocks above
/// its mmap threshold with fresh mappings, and that threshold moves with the sizes last freed, so
/// whether a 16 MiB temporary is a page-faulting mmap or a reused heap block depends on the order
/// of earlier frees: a 128^3 dam break ran 17% slower in every stage, the pressure solve too, when
/// nothing but the particle arrays' sizes had changed (bench/RESULTS.md, issue #9). Blocks above
/// 32 MiB (glibc's largest threshold: a cell array of doubles beyond 160^3, the particle arrays
/// of a 128^3 run) were mapped afresh every step whatever the threshold. So this serves every
/// block from the heap (no mmap; the threshold stays at 32 MiB should the user re-enable it) and
/// keeps freed heap memory instead of trimming it: the stages reuse each other's freed scratch,
/// which keeps the peak at the largest stage's need rather than the sum that buffers held per
/// stage would cost (+5-9% measured at 64^3), and no step faults in fresh pages. The resident
/// size no longer falls between steps. One arena serves every thread: with glibc's per-thread
/// arenas a block a worker frees stays in its arena, out of reach of the next stage's
/// allocations on other threads, and the 128^3 dam break at 2 threads peaked 58 MiB higher
/// (703 against 658 MiB, the step no faster; bench/RESULTS.md issue #9). Few allocations happen
/// inside parallel loops (the FAB stages' ghost and candidate lists), so the one arena's lock is
/// hardly contended; measured on 2 cores only. Threads that allocated before the call keep their
/// own arenas, so the CLI's main and the Python module's import call it first, and the
/// Simulation constructor again (once per process; glibc settings the user's MALLOC_*
/// environment variables make win: they are left as set).
void reuseFreedMemoryAcrossSteps();

/// `v.resize(n)` for per-step buffers whose size follows the liquid: when n outgrows the
/// capacity it grows to n + n / 16, not to twice the old size as `resize` would. Solver
/// vectors resized a little larger each step held up to twice the rows they used (22 MiB of
/// the 128^3 dam break's peak, bench/RESULTS.md issue #9).
template <typename T>
void resizeFitted(std::vector<T>& v, size_t n)
{
    if (n > v.capacity()) v.reserve(n + n / 16);
    v.resize(n);
}

} // namespace fabsim
