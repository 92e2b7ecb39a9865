/// @brief Counter-based random numbers: the value depends only on (seed, key), never on which
/// thread asks or in what order, so seeding is reproducible at any thread count.
#pragma once

#include <cstdint>

namespace fabsim {

/// SplitMix64 finaliser [Steele, Lea & Flood 2014] applied to a combined key.
constexpr uint64_t hashMix(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// Uniform double in [0, 1) from (seed, a, b).
constexpr double uniform01(uint64_t seed, uint64_t a, uint64_t b)
{
    const uint64_t h = hashMix(hashMix(hashMix(seed) ^ a) ^ b);
    return double(h >> 11) * (1.0 / 9007199254740992.0);
}

} // namespace fabsim
