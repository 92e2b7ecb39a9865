/// @brief reuseFreedMemoryAcrossSteps: a step's large temporaries come back without page faults.
#include "fabsim/core/Allocator.h"

#include <gtest/gtest.h>

#include <sys/resource.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>

namespace {

long minorFaults()
{
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_minflt;
}

/// Allocates, writes and frees `bytes`; returns the minor page faults that took.
long faultsOfATemporary(size_t bytes)
{
    const long before = minorFaults();
    {
        std::unique_ptr<char[]> block(new char[bytes]);
        std::memset(block.get(), 1, bytes);
        volatile char sink = block[bytes / 2];
        (void)sink;
    }
    return minorFaults() - before;
}

} // namespace

TEST(Allocator, ATemporaryAboveGlibcsLargestMmapThresholdIsReusedWithoutPageFaults)
{
#if defined(__GLIBC__)
    if (std::getenv("MALLOC_MMAP_MAX_") || std::getenv("MALLOC_MMAP_THRESHOLD_"))
        GTEST_SKIP() << "the user's MALLOC_* settings win over reuseFreedMemoryAcrossSteps";
    fabsim::reuseFreedMemoryAcrossSteps();
    // 64 MiB: above the 32 MiB that M_MMAP_THRESHOLD can reach, so a mapped block would be
    // returned on free and fault in all 16384 pages again on the next step.
    const size_t bytes = size_t(64) << 20;
    const long first = faultsOfATemporary(bytes);
    const long second = faultsOfATemporary(bytes);
    const long third = faultsOfATemporary(bytes);
    EXPECT_GT(first, 1000); // the pages were new once (the measure sees faults)
    EXPECT_LT(second, 200);
    EXPECT_LT(third, 200);
#else
    GTEST_SKIP() << "glibc only";
#endif
}

TEST(Allocator, WorkerThreadsAllocateFromTheOneArena)
{
#if defined(__GLIBC__)
    if (std::getenv("MALLOC_ARENA_MAX")) GTEST_SKIP() << "the user's MALLOC_ARENA_MAX wins over reuseFreedMemoryAcrossSteps";
    // In a fresh process (threads earlier tests started would keep their own arenas): two
    // threads allocating at once; with per-thread arenas the second would get its own (a
    // scratch program without the call counted 3 heaps).
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_EXIT(
        {
            fabsim::reuseFreedMemoryAcrossSteps();
            std::thread a([] { faultsOfATemporary(size_t(1) << 20); });
            std::thread b([] { faultsOfATemporary(size_t(1) << 20); });
            a.join();
            b.join();
            char* text = nullptr;
            size_t length = 0;
            FILE* out = open_memstream(&text, &length);
            if (!out) std::exit(2);
            malloc_info(0, out);
            std::fclose(out);
            const std::string info(text, length);
            std::free(text);
            size_t heaps = 0;
            for (size_t at = info.find("<heap nr="); at != std::string::npos; at = info.find("<heap nr=", at + 1)) ++heaps;
            std::fprintf(stderr, "heaps: %zu\n", heaps);
            std::exit(heaps == 1 ? 0 : 1);
        },
        ::testing::ExitedWithCode(0), "heaps: 1");
#else
    GTEST_SKIP() << "glibc only";
#endif
}
