/// @brief Small simulation set-ups shared by the solver tests (analytic initial states).
#pragma once

#include "fabsim/solver/Simulation.h"

#include <cmath>
#include <functional>

namespace fabsim::testscenes {

/// Box domain [0, n * dx]^3 with the given resolution.
inline SimulationParams boxParams(const Vec3i& resolution, double dx)
{
    SimulationParams p;
    p.grid.resolution = resolution;
    p.grid.dx = dx;
    p.grid.origin = Vec3d(0.0);
    return p;
}

/// A motion from `start` at `velocity` (m/s), unturned, keyed at t = 0 and t = `duration` (s).
inline RigidMotion translation(const Vec3d& start, const Vec3d& velocity, double duration)
{
    return RigidMotion({Keyframe{0.0, start, Quat()}, Keyframe{duration, start + velocity * duration, Quat()}}, Vec3d(0.0));
}

/// Advance `sim` by `duration` seconds in CFL substeps (frame loop), returning the frame reports.
inline std::vector<FrameReport> runFor(Simulation& sim, double duration)
{
    std::vector<FrameReport> frames;
    const int count = int(std::lround(duration * sim.params().frameRate));
    for (int f = 0; f < count; ++f) frames.push_back(sim.advanceFrame());
    return frames;
}

/// A FAB shape that forwards everything to `inner` but the seeding's shortcuts that a shape may
/// offer (FabShape::keepsMaterialNear): the same FAB, seeded the long way.
class WithoutSeedingShortcuts final : public fab::FabShape {
public:
    explicit WithoutSeedingShortcuts(fab::FabShapePtr inner) : mInner(std::move(inner)) {}
    fab::BoundaryPtr at(double t) const override { return mInner->at(t); }
    Vec3d velocity(const Vec3d& x, double t) const override { return mInner->velocity(x, t); }
    Mat3d velocityGradient(const Vec3d& x, double t, double h) const override { return mInner->velocityGradient(x, t, h); }
    bool isStatic() const override { return mInner->isStatic(); }
    double maxSpeed(double t0, double t1, const Aabb& region) const override { return mInner->maxSpeed(t0, t1, region); }
    double maxSpeedRelativeTo(const fab::MaterialVelocity& m, double t0, double t1, const Aabb& region) const override
    {
        return mInner->maxSpeedRelativeTo(m, t0, t1, region);
    }
    bool mayEnter(const fab::MaterialVelocity& m, const Vec3d& x, double t0, double t1) const override
    {
        return mInner->mayEnter(m, x, t0, t1);
    }
    fab::BoundaryPtr sampleAt(double t) const override { return mInner->sampleAt(t); }
    fab::BoundaryPtr outputAt(double t) const override { return mInner->outputAt(t); }

private:
    fab::FabShapePtr mInner;
};

/// A calm lake (depth `depth`) seen through a 1 m square window, open at the top, carried by
/// `motion` (local frame: the window centred on the origin) [SS17 Fig. 3d]: a FAB "lake" (the
/// lake minus the window) whose material holds still (or, `naive`, moves with the window: the
/// kinematic walls of Sec. 3), and the window's water seeded at rest.
/// `shortcuts` false seeds the lake without FabShape::keepsMaterialNear (WithoutSeedingShortcuts).
/// `others` follow the lake in the FAB list.
inline Simulation lakeWindow(const Vec3i& resolution, double dx, const RigidMotion& motion, bool naive = false,
                             double depth = 0.5, bool shortcuts = true, const std::function<void(SimulationParams&)>& adjust = {},
                             fab::MaterialVelocityPtr material = nullptr, std::vector<KinematicSolid> solids = {},
                             std::vector<fab::Fab> others = {})
{
    const ShapePtr water = makeIntersection({makeBox({-10, -10, -10}, {10, 10, 10}), makeHalfSpace({0, 0, depth}, {0, 0, 1})});
    const ShapePtr cavity = makeBox({-0.5, -0.5, -1.0}, {0.5, 0.5, 5.0});
    fab::Fab lake;
    lake.name = "lake";
    lake.shape = fab::makeRigidFabShape({makeDifference(water, cavity), motion});
    if (!shortcuts) lake.shape = std::make_shared<WithoutSeedingShortcuts>(lake.shape);
    lake.material = naive ? nullptr : material ? material : fab::makeConstantVelocity(Vec3d(0.0));
    SimulationParams params = boxParams(resolution, dx);
    if (adjust) adjust(params);
    others.insert(others.begin(), lake);
    Simulation sim(params, std::move(solids), std::move(others));
    struct Placed final : Shape { // the window's water where the window starts
        const RigidMotion* motion;
        RigidState start;
        ShapePtr local;
        double signedDistance(const Vec3d& x) const override { return local->signedDistance(motion->toLocal(start, x)); }
        Aabb bounds() const override { return Aabb::infinite(); }
    } initial;
    initial.motion = &motion;
    initial.start = motion.at(0.0);
    initial.local = makeIntersection({water, cavity});
    sim.addLiquid(initial, Vec3d(0.0));
    return sim;
}

} // namespace fabsim::testscenes
