/// @brief Simulation's frame loop: `advanceFrame` substeps to the next frame boundary.
#include "TestScenes.h"
#include "fabsim/core/Error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace fabsim;

TEST(Simulation, AdvanceFrameEndsOnTheNextFrameBoundaryFromAnywhereInAFrame)
{
    // From a boundary a whole frame; from part-way into a frame (after `advance`, as Python's
    // `step` does, or a frame stopped between substeps) only the rest of it, so frames stay on
    // the frame grid the outputs are numbered by.
    SimulationParams params = testscenes::boxParams({16, 16, 16}, 1.0 / 16);
    Simulation sim(params, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.5}), Vec3d(0.0));
    const double frame = 1.0 / params.frameRate;
    sim.advanceFrame();
    EXPECT_NEAR(sim.time(), frame, 1e-12);
    sim.advance(0.3 * frame);
    double lastFraction = 0.0;
    const FrameReport rest = sim.advanceFrame([&](const StepReport&, double fraction) { lastFraction = fraction; });
    EXPECT_NEAR(sim.time(), 2 * frame, 1e-12);
    EXPECT_NEAR(lastFraction, 1.0, 1e-9); // the progress is of the whole frame
    EXPECT_GE(rest.substeps, 1);
    sim.advanceFrame();
    EXPECT_NEAR(sim.time(), 3 * frame, 1e-12);
    // Within rounding of a boundary is on it: a whole frame, not a sliver.
    sim.advance(1e-13 * frame);
    sim.advanceFrame();
    EXPECT_NEAR(sim.time(), 4 * frame, 1e-9 * frame);
}

TEST(Simulation, ADivergedStepStopsWithAMessageNotACrash)
{
    // A velocity that is not finite (what absurd scene values lead to) must not reach the
    // positions, where every grid index is taken from: the step stops with an error naming the
    // usual causes.
    SimulationParams params = testscenes::boxParams({16, 16, 16}, 1.0 / 16);
    Simulation sim(params, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.5}), Vec3d(0.0));
    sim.particles().setVelocity(7, Vec3d(std::numeric_limits<double>::infinity(), 0.0, 0.0));
    try {
        sim.advance(1e-3);
        FAIL() << "a step with an infinite velocity went through";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("the simulation diverged"), std::string::npos) << e.what();
    }
}
