/// @brief Process-wide allocator settings for a time-stepping simulation.
#pragma once

namespace fabsim {

/// Keeps the step's large temporaries in the process instead of mapping them afresh each step.
///
/// Stages allocate and free grid- and particle-sized scratch every step. glibc serves blocks above
/// its mmap threshold with fresh mappings, and that threshold moves with the sizes last freed, so
/// whether a 16 MiB temporary is a page-faulting mmap or a reused heap block depends on the order
/// of earlier frees: a 128^3 dam break ran 17% slower in every stage, the pressure solve too, when
/// nothing but the particle arrays' sizes had changed (bench/RESULTS.md, issue #9). This fixes
/// the threshold at 32 MiB (glibc's largest) and keeps freed heap memory instead of trimming it:
/// peak memory is unchanged, the resident size no longer falls between steps. Called by the
/// Simulation constructor (once per process; other glibc settings by the user's MALLOC_*
/// environment variables win: they are left as set).
void reuseFreedMemoryAcrossSteps();

} // namespace fabsim
