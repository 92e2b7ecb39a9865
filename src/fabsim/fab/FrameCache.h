/// @brief Internal to fab/: the few loaded frames of a per-frame sequence (shapes, velocities).
#pragma once

#include <cstdlib>
#include <map>

namespace fabsim::fab::detail {

/// Erase entries of `frames` (keyed by frame index) farthest from `index` until fewer than
/// `keep` remain, making room for frame `index`.
template <typename Value>
void evictFarthest(std::map<int, Value>& frames, int index, size_t keep)
{
    while (!frames.empty() && frames.size() >= keep) {
        auto far = frames.begin();
        for (auto it = frames.begin(); it != frames.end(); ++it)
            if (std::abs(it->first - index) > std::abs(far->first - index)) far = it;
        frames.erase(far);
    }
}

} // namespace fabsim::fab::detail
