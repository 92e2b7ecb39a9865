/// @brief Per-stage wall-clock accounting: one RAII timer inside each stage.
#pragma once

#include <array>
#include <chrono>
#include <string_view>

namespace fabsim {

enum class Stage { FabShapes, FabBands, Sort, ParticlesToGrid, Forces, Surface, FabSurface, Boundary, Projection,
                   Extrapolation, GridToParticles, FabDamping, Advection, Separation, Density, MaterialSet, Reseeding, Count };

constexpr std::array<std::string_view, size_t(Stage::Count)> kStageNames = {
    "fab_shapes", "fab_bands", "sort", "p2g", "forces", "surface", "fab_surface", "boundary", "projection",
    "extrapolation", "g2p", "fab_damping", "advection", "separation", "density", "material_set", "reseeding"};

/// Seconds spent per stage; add with `+=` to accumulate over substeps.
struct StageTimes {
    std::array<double, size_t(Stage::Count)> seconds{};

    double& operator[](Stage s) { return seconds[size_t(s)]; }
    double operator[](Stage s) const { return seconds[size_t(s)]; }
    StageTimes& operator+=(const StageTimes& o)
    {
        for (size_t n = 0; n < seconds.size(); ++n) seconds[n] += o.seconds[n];
        return *this;
    }
    double total() const
    {
        double t = 0;
        for (double s : seconds) t += s;
        return t;
    }
};

/// Adds the lifetime of the scope to `times[stage]`; null `times` disables timing.
class ScopedStageTimer {
public:
    ScopedStageTimer(StageTimes* times, Stage stage)
        : mTimes(times), mStage(stage), mStart(std::chrono::steady_clock::now())
    {
    }
    ~ScopedStageTimer()
    {
        if (mTimes)
            (*mTimes)[mStage] +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
    }
    ScopedStageTimer(const ScopedStageTimer&) = delete;
    ScopedStageTimer& operator=(const ScopedStageTimer&) = delete;

private:
    StageTimes* mTimes;
    Stage mStage;
    std::chrono::steady_clock::time_point mStart;
};

} // namespace fabsim
