/// @brief A FAB's narrow band (fab/FabBand.h): exact within the band on both lattices, the sign
/// exact and the value a bound beyond it, for a shape turned about a general axis and for a shape
/// deformed by waves; the band is queried instead of the whole grid; static FABs build it once.
#include "TestScenes.h"

#include "fabsim/core/Strata.h"
#include "fabsim/fab/Fab.h"
#include "fabsim/fab/FabBand.h"
#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"
#include "fabsim/solver/Boundary.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <atomic>
#include <tuple>

using namespace fabsim;

namespace {

struct BandCheck {
    size_t points = 0, inBand = 0, mismatches = 0, wrongSign = 0, tooSmall = 0, notBelow = 0;
    double nearestMismatch = std::numeric_limits<double>::infinity(); ///< |distance| of the nearest mismatch, m
    size_t queries = 0;
};

/// Every lattice point of `band` against a direct query of `shape`.
BandCheck check(const BoundaryField& shape, const GridSpec& spec, fab::FabBand::Lattice lattice, fab::FabBand::Width width)
{
    fab::FabBand band;
    band.build(shape, spec, lattice, width, 0.0);
    BandCheck c;
    c.queries = band.queries();
    const Vec3i n = band.size();
    const double offset = lattice == fab::FabBand::Lattice::Nodes ? 0.0 : 0.5;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                ++c.points;
                const double exact = shape.signedDistance(spec.origin + Vec3d(i + offset, j + offset, k + offset) * spec.dx);
                const double value = band(i, j, k);
                const double side = exact < 0.0 ? width.inside : width.outside;
                if (std::abs(exact) < side) {
                    ++c.inBand;
                    // Exact: the shape's own value, bit for bit, or where the shape is one plane
                    // around the point the plane's distance (FabBand.cc), the same to rounding.
                    const Vec3d x = spec.origin + Vec3d(i + offset, j + offset, k + offset) * spec.dx;
                    const bool plane = shape.localForm(x, side).kind == LocalForm::Kind::Plane;
                    if (plane ? std::abs(value - exact) > 1e-12 : value != exact) {
                        ++c.mismatches;
                        c.nearestMismatch = std::min(c.nearestMismatch, std::abs(exact));
                    }
                    continue;
                }
                c.wrongSign += (value < 0.0) != (exact < 0.0);
                c.tooSmall += std::abs(value) < side;
                c.notBelow += std::abs(value) > std::abs(exact) + 1e-12; // a bound, never farther than the truth
            }
    return c;
}

/// Both lattices of `shape` in a band of 4.87 cells (the ghosts' and seeding's width): exact
/// within it, the sign exact beyond (and, for a true distance, a value that bounds it).
void expectExactBands(const BoundaryField& shape, const GridSpec& spec, bool trueDistance)
{
    for (const auto lattice : {fab::FabBand::Lattice::CellCentres, fab::FabBand::Lattice::Nodes}) {
        const BandCheck c = check(shape, spec, lattice, {4.87 * spec.dx, 4.87 * spec.dx});
        std::printf("lattice %d: %zu points, %zu in the band, %zu queries (%.2f per band point)\n", int(lattice), c.points,
                    c.inBand, c.queries, double(c.queries) / double(c.inBand));
        EXPECT_GT(c.inBand, 1000u);
        EXPECT_EQ(c.mismatches, 0u);
        EXPECT_EQ(c.wrongSign, 0u);
        EXPECT_EQ(c.tooSmall, 0u);
        if (trueDistance) {
            EXPECT_EQ(c.notBelow, 0u);
        }
        // The band, not the grid, is queried. A flat band of half-width w is queried over
        // 2 (w + 1.5 x 0.87 dx) + 2 dx (blocks of 2^3 points), plus 8 block and 1 tile centre
        // per 64 points of a band tile: 1.6 queries per band point at w = 4.87 dx; 1.75 allowed.
        EXPECT_LT(double(c.queries), 1.75 * double(c.inBand));
    }
}

} // namespace

TEST(FabBand, TurnedShapeIsExactInTheBandAndBoundedBeyondOnBothLattices)
{
    GridSpec spec;
    spec.resolution = {80, 72, 64};
    spec.dx = 1.0 / 64;
    // A cube turned 37 degrees about (1, 2, 3) with a spherical bite, inside the domain.
    const RigidMotion turn({Keyframe{0.0, {0.6, 0.55, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 37 * kPi / 180)}},
                           Vec3d(0.0));
    const MovingShape cube{makeDifference(makeBox(Vec3d(-0.3), Vec3d(0.3)), makeSphere({0.3, 0.3, 0.3}, 0.2)), turn};
    const RigidBoundary field(cube, 0.0);
    expectExactBands(field, spec, true);
}

TEST(FabBand, NarrowerOutsideIsExactOnEachSideAndQueriesLess)
{
    // The stages' widths: the ghosts' 3.87 cells inside, the union's 2.87 cells outside
    // (Simulation::surfaceWidth). Each side exact to its own width, bounded beyond; fewer
    // queries than the band as wide outside as inside.
    GridSpec spec;
    spec.resolution = {64, 60, 56};
    spec.dx = 1.0 / 56;
    const RigidMotion turn({Keyframe{0.0, {0.55, 0.5, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(-2, 1, 3)), 29 * kPi / 180)}},
                           Vec3d(0.0));
    const MovingShape cube{makeDifference(makeBox(Vec3d(-0.28), Vec3d(0.28)), makeSphere({-0.25, 0.2, 0.3}, 0.18)), turn};
    const RigidBoundary field(cube, 0.0); // holds a reference to the shape
    for (const auto lattice : {fab::FabBand::Lattice::CellCentres, fab::FabBand::Lattice::Nodes}) {
        const BandCheck narrow = check(field, spec, lattice, {3.87 * spec.dx, 2.87 * spec.dx});
        const BandCheck wide = check(field, spec, lattice, {3.87 * spec.dx, 3.87 * spec.dx});
        std::printf("lattice %d: outside 2.87 cells %zu queries, 3.87 cells %zu\n", int(lattice), narrow.queries, wide.queries);
        EXPECT_GT(narrow.inBand, 1000u);
        EXPECT_EQ(narrow.mismatches, 0u);
        EXPECT_EQ(narrow.wrongSign, 0u);
        EXPECT_EQ(narrow.tooSmall, 0u);
        EXPECT_EQ(narrow.notBelow, 0u);
        // A flat band's queried depth goes from 2 (3.87 + 1.3) + 2 to (3.87 + 2.87 + 2.6) + 2 cells.
        EXPECT_LT(double(narrow.queries), 0.95 * double(wide.queries));
    }
}

TEST(FabBand, WaveDeformedShapeIsExactInTheBandWithTheRightSignBeyond)
{
    // Three waves off the axes (kd = inf, sum k a = 0.44) deforming "the sea minus a window".
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0},
                                               {{0.5, std::sqrt(0.75), 0}, 0.06, 3.0, 0.52},
                                               {{std::sqrt(0.5), -std::sqrt(0.5), 0}, 0.05, 2.5, 1.31}};
    auto train = std::make_shared<const ocean::WaveTrain>(waves);
    const ShapePtr sea = makeHalfSpace({0, 0, 0}, {0, 0, 1});
    const ShapePtr window = makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10});
    const MovingShape label{makeDifference(sea, window), {}};
    const fab::FabShapePtr shape = ocean::makeWaveFabShape(train, label);
    // The water and 0.5 m of air (2.2 sums of amplitudes): the band's 4.87 cells over the crests.
    GridSpec spec;
    spec.resolution = {40, 40, 22};
    spec.dx = 0.125;
    spec.origin = {0.0, 0.0, -2.25};
    expectExactBands(*shape->at(0.7), spec, false);
    // And at eight more times. The band's tiles are bounded from their centres with a
    // 1.5-Lipschitz distance; in the air over the window that held at t = 0.7 s only, until the
    // deformed distance mapped each feature of the label shape by its own normal (it jumped
    // where the nearest feature changed: the window's x and y walls, 0.515 -> 0.809 m a cell
    // apart) and the map continued to first order above the still surface (its e^{kh}
    // continuation folded: 0.23 m read 0.5 m above still water over the window's middle).
    // Before, 14 of these 16 bands held 1-9 bounds where the band is exact, the nearest 1.8
    // cells from the zero (bench/RESULTS.md, issue #8).
    for (const double t : {0.1, 0.3, 0.5, 0.9, 1.1, 1.3, 1.7, 2.3}) {
        const fab::BoundaryPtr at = shape->at(t);
        for (const auto lattice : {fab::FabBand::Lattice::CellCentres, fab::FabBand::Lattice::Nodes}) {
            const BandCheck c = check(*at, spec, lattice, {4.87 * spec.dx, 4.87 * spec.dx});
            std::printf("t = %.1f s, lattice %d: %zu points in the band, %zu of them bounds (the nearest %.2f cells from the zero)\n",
                        t, int(lattice), c.inBand, c.mismatches, c.mismatches ? c.nearestMismatch / spec.dx : 0.0);
            EXPECT_EQ(c.mismatches, 0u) << t;
            EXPECT_EQ(c.wrongSign, 0u) << t;
            EXPECT_EQ(c.tooSmall, 0u) << t;
        }
    }
}

TEST(FabBand, StaticFabBuildsItsBandsOnceAndMovingOneEveryStep)
{
    // The lake window of the window tests, held still and moving: the band stage costs time only
    // when a band is built.
    const auto bandSeconds = [](const RigidMotion& motion, int steps) {
        Simulation sim = testscenes::lakeWindow({24, 24, 12}, 1.0 / 16, motion);
        std::vector<double> seconds;
        for (int s = 0; s < steps; ++s) {
            const StepReport report = sim.advance(1.0 / 96);
            (void)report;
            seconds.push_back(sim.stageTimes()[Stage::FabBands]);
        }
        return seconds;
    };
    const std::vector<double> still = bandSeconds(RigidMotion({Keyframe{0.0, {0.75, 0.75, 0}, {}}}, Vec3d(0.0)), 4);
    EXPECT_GT(still[0], 0.0);
    EXPECT_EQ(still[1], still[0]); // step 2 on: reused, retimed
    EXPECT_EQ(still[3], still[0]);
    const RigidMotion moving({Keyframe{0.0, {0.75, 0.75, 0}, {}}, Keyframe{10.0, {10.75, 0.75, 0}, {}}}, Vec3d(0.0));
    const std::vector<double> moved = bandSeconds(moving, 4);
    for (int s = 1; s < 4; ++s) EXPECT_GT(moved[size_t(s)], moved[size_t(s - 1)]) << "step " << s;

    fab::Fab f;
    f.shape = fab::makeRigidFabShape({makeBox(Vec3d(0.0), Vec3d(1.0)), {}});
    f.material = fab::makeConstantVelocity({1, 0, 0});
    EXPECT_TRUE(f.isStatic());
    f.material = fab::makeRigidVelocity({0, 0, 0}, {0, 0, 1}, Vec3d(0.5));
    EXPECT_TRUE(f.isStatic());
    f.shape = fab::makeRigidFabShape({makeBox(Vec3d(0.0), Vec3d(1.0)), moving});
    EXPECT_FALSE(f.isStatic());
}

TEST(FabBand, SeedingBandFollowsTheRelativeSpeedOfMaterialAndShape)
{
    // A wave FAB rides its own ocean: only its label motion moves material through its surface,
    // so the seeding band is the margin alone for a window at rest in label space, and for a
    // moving window the bound covers the measured |m - s| without the ocean's orbital speed.
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}};
    auto train = std::make_shared<const ocean::WaveTrain>(waves);
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const RigidMotion drift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {3.0, 4.0, 0.0}, {}}}, Vec3d(0.0)); // 0.5 m/s
    const Aabb region{{0, 0, -2}, {5, 5, 0.5}};
    fab::Fab still, moving, other;
    still.shape = ocean::makeWaveFabShape(train, {label, {}});
    still.material = ocean::makeWaveMaterial(train);
    moving.shape = ocean::makeWaveFabShape(train, {label, drift});
    moving.material = still.material;
    other.shape = still.shape;
    other.material = ocean::makeWaveMaterial(std::make_shared<const ocean::WaveTrain>(waves)); // another ocean
    EXPECT_EQ(still.maxRelativeSpeed(0.5, 0.6, region), 0.0);
    const double orbital = still.maxMaterialSpeed(0.5, 0.6, region);
    EXPECT_GT(orbital, 0.3);
    EXPECT_NEAR(other.maxRelativeSpeed(0.5, 0.6, region), orbital + other.maxShapeSpeed(0.5, 0.6, region), 1e-12);
    double measured = 0.0;
    for (int i = 0; i <= 20; ++i)
        for (int j = 0; j <= 20; ++j)
            for (int k = 0; k <= 8; ++k) {
                const Vec3d x(0.25 * i, 0.25 * j, -2.0 + 0.25 * k);
                const double t = 0.5 + 0.005 * k;
                measured = std::max(measured, length(moving.materialVelocity(x, t) - moving.shape->velocity(x, t)));
            }
    const double bound = moving.maxRelativeSpeed(0.5, 0.6, region);
    std::printf("moving window: |m - s| measured %.4f m/s, bound %.4f, orbital speed bound %.4f\n", measured, bound, orbital);
    EXPECT_GE(bound, measured);
    EXPECT_LT(bound, 1.5 * measured); // tight: the orbital motion is not in it
    EXPECT_GT(measured, 0.45);
    // The naive wall is its own material.
    fab::Fab naive;
    naive.shape = fab::makeRigidFabShape({makeBox(Vec3d(0.0), Vec3d(1.0)), drift});
    EXPECT_EQ(naive.maxRelativeSpeed(0.5, 0.6, region), 0.0);
}

TEST(FabBand, AirOverTheSeaNeverEntersAWaveFabThatLiesInTheWater)
{
    // The seeding follows candidates just outside a FAB in sub-steps only where the material may
    // enter it (FabShape::mayEnter): a wave window's label shape lies in h <= 0, its material is
    // the water, and the air over the sea (label h > 0) moves with the surface. A point in the
    // water may enter; a shape lifted above h = 0 or tilted, or another ocean's material, may
    // be entered anywhere.
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}};
    auto train = std::make_shared<const ocean::WaveTrain>(waves);
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const RigidMotion drift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {3.0, 4.0, 0.0}, {}}}, Vec3d(0.0));
    const RigidMotion lift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {0.0, 0.0, 0.5}, {}}}, Vec3d(0.0));
    const RigidMotion tilt({Keyframe{0.0, {}, {}}, Keyframe{10.0, {}, Quat::fromAxisAngle({1, 0, 0}, 0.1)}}, Vec3d(0.0));
    const fab::MaterialVelocityPtr material = ocean::makeWaveMaterial(train);
    const fab::MaterialVelocityPtr other = ocean::makeWaveMaterial(std::make_shared<const ocean::WaveTrain>(waves));
    const auto moving = ocean::makeWaveFabShape(train, {label, drift});
    int air = 0, water = 0;
    for (int i = 0; i < 20; ++i) {
        const double x = 0.21 * i, y = 0.13 * i, eta = train->surfaceHeight(x, y, 1.0);
        air += !moving->mayEnter(*material, {x, y, eta + 0.01 + 0.05 * i}, 1.0, 1.02);
        water += moving->mayEnter(*material, {x, y, eta - 0.01 - 0.05 * i}, 1.0, 1.02);
    }
    EXPECT_EQ(air, 20);
    EXPECT_EQ(water, 20);
    const Vec3d above(1.0, 1.0, 0.3);
    EXPECT_TRUE(moving->mayEnter(*other, above, 1.0, 1.02));
    EXPECT_TRUE(ocean::makeWaveFabShape(train, {label, lift})->mayEnter(*material, above, 1.0, 1.02));
    EXPECT_TRUE(ocean::makeWaveFabShape(train, {label, tilt})->mayEnter(*material, above, 1.0, 1.02));
    EXPECT_TRUE(fab::makeRigidFabShape({label, drift})->mayEnter(*material, above, 1.0, 1.02));
}

TEST(FabBand, TheBoundaryTakesTheMaterialVelocitysMeanOverTheStep)
{
    // FabBoundary(fab, t0, t1) is the FAB over the step: its shape at t1 and, on its faces, the
    // mean of the material velocity at t0 and t1 (the trapezoid rule for the step's flux), the
    // same point by point and in a batch longer than its chunk of 64; with t0 == t1, the value
    // at t1. Material: a swell, whose velocity turns by 0.4 rad over the step.
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}};
    auto train = std::make_shared<const ocean::WaveTrain>(waves);
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const RigidMotion drift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {3.0, 4.0, 0.0}, {}}}, Vec3d(0.0));
    fab::Fab fab;
    fab.shape = ocean::makeWaveFabShape(train, {label, drift});
    fab.material = ocean::makeWaveMaterial(train);
    const double t0 = 1.0, t1 = 1.1;
    const fab::FabBoundary step(fab, t0, t1), instant(fab, t1, t1);
    const fab::BoundaryPtr shapeAtEnd = fab.shape->at(t1);
    std::vector<Vec3d> xs;
    for (int n = 0; n < 150; ++n) xs.push_back({0.3 + 0.037 * n, 0.2 + 0.011 * n, -0.05 - 0.004 * n});
    std::vector<Vec3d> batch(xs.size()), batchAtEnd(xs.size());
    step.velocities(xs, batch);
    instant.velocities(xs, batchAtEnd);
    double worst = 0, worstEnd = 0, turned = 0;
    for (size_t n = 0; n < xs.size(); ++n) {
        const Vec3d m0 = fab.material->velocity(xs[n], t0), m1 = fab.material->velocity(xs[n], t1);
        worst = std::max({worst, length(batch[n] - (m0 + m1) * 0.5), length(step.velocity(xs[n]) - (m0 + m1) * 0.5)});
        worstEnd = std::max({worstEnd, length(batchAtEnd[n] - m1), length(instant.velocity(xs[n]) - m1)});
        turned = std::max(turned, length(m1 - m0));
        EXPECT_EQ(step.signedDistance(xs[n]), shapeAtEnd->signedDistance(xs[n]));
    }
    EXPECT_LT(worst, 1e-12);
    EXPECT_LT(worstEnd, 1e-12);
    EXPECT_GT(turned, 0.1); // the two instants differ: the mean is not either one
}

namespace {

/// Every cell of `spec` asked for its leaving labels (FabShape::leavingMaterial) against the
/// brute-force set of the label lattice's points (n + 1/2 strata across from the grid's corner,
/// below h = 0 down) that the label shape holds at t0 and not at t1, within the slack, whose
/// position at t0 lies in the grid. Returns the cells that could not say.
struct LeavingCount {
    size_t found = 0, expected = 0, exactlyLeaving = 0, missing = 0, misplaced = 0, duplicates = 0, fallbacks = 0;
    double worst = 0; ///< largest position difference of a matched pair (m)
};
LeavingCount countLeaving(const ocean::OceanMapPtr& ocean, const MovingShape& moving, const ocean::InverseCachePtr& cache,
                          const GridSpec& spec, double t0, double t1)
{
    const fab::MaterialVelocityPtr material = ocean::makeWaveMaterial(ocean, ocean::MaterialDepth::Orbital, cache);
    const auto shape = ocean::makeWaveFabShape(ocean, moving, cache);
    shape->at(t0); // the lattices, as the step's shapes make them
    shape->at(t1);
    const double stratum = 0.5 * spec.dx, slack = 0.1 * ocean->displacementBound();
    LeavingCount n;
    std::vector<std::pair<Vec3d, Vec3d>> found, cellPairs;
    for (int k = 0; k < spec.resolution[2]; ++k)
        for (int j = 0; j < spec.resolution[1]; ++j)
            for (int i = 0; i < spec.resolution[0]; ++i) {
                cellPairs.clear();
                if (!shape->leavingMaterial(*material, spec, {i, j, k}, stratum, t0, t1, cellPairs)) {
                    ++n.fallbacks;
                    continue;
                }
                for (const auto& p : cellPairs) n.misplaced += spec.cellOf(p.first) != Vec3i(i, j, k);
                found.insert(found.end(), cellPairs.begin(), cellPairs.end());
            }
    const Aabb grid{spec.origin, spec.maxCorner()};
    const Vec3d reach(ocean->displacementBound() + 2 * spec.dx);
    const RigidState s0 = moving.motion.at(t0), s1 = moving.motion.at(t1);
    std::vector<std::pair<Vec3d, Vec3d>> expected;
    for (int nz = int(std::floor((spec.origin[2] - reach[2]) / stratum)); nz <= -1; ++nz)
        for (int ny = -int(reach[1] / stratum) - 1; ny < int((grid.max[1] - grid.min[1] + reach[1]) / stratum) + 1; ++ny)
            for (int nx = -int(reach[0] / stratum) - 1; nx < int((grid.max[0] - grid.min[0] + reach[0]) / stratum) + 1; ++nx) {
                const Vec3d l(spec.origin[0] + (nx + 0.5) * stratum, spec.origin[1] + (ny + 0.5) * stratum, (nz + 0.5) * stratum);
                const double d0 = moving.signedDistance(s0, l), d1 = moving.signedDistance(s1, l);
                if (!(d0 < slack) || d1 < -slack || d0 == d1) continue;
                const Vec3d x0 = ocean->position(l, t0);
                const Vec3d f = spec.worldToIndex(x0);
                if (!(f[0] >= 0 && f[1] >= 0 && f[2] >= 0 && f[0] < spec.resolution[0] && f[1] < spec.resolution[1] &&
                      f[2] < spec.resolution[2]))
                    continue;
                expected.emplace_back(x0, ocean->position(l, t1));
                n.exactlyLeaving += d0 < 0.0 && d1 >= 0.0;
            }
    const auto order = [](const std::pair<Vec3d, Vec3d>& a, const std::pair<Vec3d, Vec3d>& b) {
        return std::tie(a.first[0], a.first[1], a.first[2]) < std::tie(b.first[0], b.first[1], b.first[2]);
    };
    std::sort(found.begin(), found.end(), order);
    std::sort(expected.begin(), expected.end(), order);
    for (size_t m = 1; m < found.size(); ++m) n.duplicates += found[m].first == found[m - 1].first;
    n.found = found.size();
    n.expected = expected.size();
    size_t f = 0;
    for (const auto& e : expected) { // both sorted: walk them together
        while (f < found.size() && order(found[f], e)) ++f;
        if (f < found.size() && found[f].first == e.first) n.worst = std::max(n.worst, length(found[f].second - e.second));
        else ++n.missing;
    }
    return n;
}

} // namespace

namespace {

/// A material that counts the points it is asked for at one time (thread-safe), forwarding all.
class CountingMaterial final : public fab::MaterialVelocity {
public:
    explicit CountingMaterial(fab::MaterialVelocityPtr m) : mMaterial(std::move(m)) {}
    Vec3d velocity(const Vec3d& x, double t) const override
    {
        count(t, 1);
        return mMaterial->velocity(x, t);
    }
    Mat3d gradient(const Vec3d& x, double t, double h) const override { return mMaterial->gradient(x, t, h); }
    Vec3d displacement(const Vec3d& x, double t) const override { return mMaterial->displacement(x, t); }
    double maxSpeed(const Aabb& region, double t) const override { return mMaterial->maxSpeed(region, t); }
    bool isSteady() const override { return mMaterial->isSteady(); }
    void sample(std::span<const Vec3d> xs, double t, std::span<Vec3d> v, std::span<Mat3d> g, double h) const override
    {
        count(t, xs.size());
        mMaterial->sample(xs, t, v, g, h);
    }
    void watch(double t) const
    {
        mWatched = t;
        mAsked = 0;
    }
    size_t asked() const { return mAsked; }

private:
    void count(double t, size_t n) const
    {
        if (t == mWatched) mAsked += n;
    }
    fab::MaterialVelocityPtr mMaterial;
    mutable double mWatched = -1.0;
    mutable std::atomic<size_t> mAsked{0};
};

} // namespace

TEST(FabBand, ClosedFacesReuseTheLastStepsEndVelocities)
{
    // A FAB's closed and cut faces take the mean of its material velocity at the step's two ends;
    // the boundary solve keeps the later ones (boundary::FaceVelocityMemory) and the next step,
    // whose earlier end that is, reads them instead of asking the ocean again. Steps of a
    // window drifting across two waves, with Newton labels and with the ocean's inverse lattice:
    // the face velocities must equal those of asking every face, bit for bit; a step that
    // follows its predecessor asks the material at its start only for the faces newly closed or
    // cut (under 5%; 20% when the cut faces were asked every time), and a step that does not (a
    // jump in time) for all of them.
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}};
    auto train = std::make_shared<const ocean::WaveTrain>(waves);
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const RigidMotion drift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {3.0, 4.0, 0.0}, {}}}, Vec3d(0.0));
    GridSpec spec;
    spec.resolution = {24, 24, 12};
    spec.dx = 0.05;
    spec.origin = {3.2, 3.3, -0.45}; // around the box's corner at t = 1, (3.8, 3.9) m
    const Aabb region{spec.origin - Vec3d(0.5), spec.maxCorner() + Vec3d(0.5)};
    for (const bool withLattice : {false, true}) {
        const ocean::InverseCachePtr cache =
            withLattice ? std::make_shared<const ocean::InverseCache>(train, region, ocean::inverseLatticeSpacing(*train, spec.dx)) : nullptr;
        const auto counting = std::make_shared<const CountingMaterial>(ocean::makeWaveMaterial(train, ocean::MaterialDepth::Orbital, cache));
        std::vector<fab::Fab> fabs(1);
        fabs[0].shape = ocean::makeWaveFabShape(train, {label, drift}, cache);
        fabs[0].material = counting;
        boundary::FaceVelocityMemory memory;
        size_t differing = 0;
        const double starts[] = {1.0, 1.02, 1.04, 1.07}; // the last one jumps
        for (int step = 0; step < 4; ++step) {
            const double t0 = starts[step], t1 = t0 + 0.02;
            fabs[0].shape->at(t0); // the lattices, as the step's shapes make them
            fabs[0].shape->at(t1);
            const BoundaryList boundaries = fab::fabBoundaries(fabs, t0, t1);
            MacGrid remembered(spec), asked(spec);
            const std::vector<boundary::BoundarySamples> withMemory{{nullptr, nullptr, &memory}};
            counting->watch(t0);
            boundary::rasterize(boundaries, asked, nullptr, {});
            const size_t all = counting->asked();
            counting->watch(t0);
            boundary::rasterize(boundaries, remembered, nullptr, withMemory);
            const size_t fewer = counting->asked();
            for (int axis = 0; axis < 3; ++axis)
                for (size_t i = 0; i < asked.boundaryVelocity()[axis].count(); ++i)
                    differing += remembered.boundaryVelocity()[axis][i] != asked.boundaryVelocity()[axis][i];
            std::printf("  %s, step %d: the material asked at the step's start for %zu points with the memory, %zu without\n",
                        withLattice ? "inverse lattice" : "Newton", step + 1, fewer, all);
            if (step == 1 || step == 2) {
                EXPECT_LT(fewer, all / 10);
            } else {
                EXPECT_EQ(fewer, all); // the first step, and one that jumps in time
            }
            EXPECT_GT(all, 1000u);
        }
        // The closed faces' pass alone (it is public) must not make the cut faces' memory look
        // current: after it, a step that follows asks the cut faces afresh (a review found
        // 1,719 of 2,381 wrong when the two lists shared one instant).
        {
            const BoundaryList between = fab::fabBoundaries(fabs, 1.09, 1.11);
            fabs[0].shape->at(1.09);
            fabs[0].shape->at(1.11);
            MacGrid alone(spec);
            const std::vector<boundary::BoundarySamples> withMemory{{nullptr, nullptr, &memory}};
            boundary::prescribeClosedCells(between, boundary::closedCells(between, spec), alone, withMemory);
            fabs[0].shape->at(1.13);
            const BoundaryList next = fab::fabBoundaries(fabs, 1.11, 1.13);
            MacGrid remembered(spec), asked(spec);
            boundary::rasterize(next, asked, nullptr, {});
            boundary::rasterize(next, remembered, nullptr, withMemory);
            for (int axis = 0; axis < 3; ++axis)
                for (size_t i = 0; i < asked.boundaryVelocity()[axis].count(); ++i)
                    differing += remembered.boundaryVelocity()[axis][i] != asked.boundaryVelocity()[axis][i];
        }
        EXPECT_EQ(differing, 0u);
    }
}

TEST(FabBand, ARasterisedRegionHoldsTheWholeGridsFacesAndLeavesTheRestAlone)
{
    // A moving scene rasterises its boundaries near the particles only (MacGrid::boundaryRegion):
    // a wave window drifting over two waves and a turned cube with a spinning material that
    // overlaps it, through regions that move between steps (layers and rows enter, leave and
    // come back), with the face velocity memory. Inside each region every face must equal the
    // whole grid's bit for bit (a layer the last region left out must not hand the memory's old
    // velocities on as current); outside, no open fraction or prescribed flag may be written
    // (the boundary velocity is held over the region only); the corners everywhere.
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}};
    auto train = std::make_shared<const ocean::WaveTrain>(waves);
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const RigidMotion drift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {3.0, 4.0, 0.0}, {}}}, Vec3d(0.0));
    GridSpec spec;
    spec.resolution = {24, 24, 16};
    spec.dx = 0.05;
    spec.origin = {3.2, 3.3, -0.45}; // around the window's corner at t = 1, (3.8, 3.9) m
    const RigidMotion turn({Keyframe{0.0, {3.7, 3.8, -0.1}, Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 0.6)},
                            Keyframe{2.0, {3.9, 3.7, -0.05}, Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 1.1)}},
                           Vec3d(0.0));
    std::vector<fab::Fab> fabs(2);
    fabs[0].shape = ocean::makeWaveFabShape(train, {label, drift});
    fabs[0].material = ocean::makeWaveMaterial(train, ocean::MaterialDepth::Orbital);
    fabs[1].shape = fab::makeRigidFabShape({makeBox(Vec3d(-0.2), Vec3d(0.2)), turn});
    fabs[1].material = fab::makeRigidVelocity({0.3, -0.2, 0.1}, {0.5, 1.0, -0.7}, Vec3d(3.7, 3.8, -0.1));
    // The third region has the first one's size at another place: the boundary velocity's
    // storage is kept, so each of its faces must be written afresh (the 99 below would show).
    const std::vector<CellBox> regions{{{2, 3, 0}, {14, 17, 7}}, {{8, 0, 4}, {24, 12, 16}}, {{4, 5, 2}, {16, 19, 9}},
                                       {{2, 3, 0}, {14, 17, 7}}, {{0, 5, 2}, {20, 24, 11}}, {{0, 0, 0}, {0, 0, 0}},
                                       {{2, 3, 0}, {14, 17, 7}}};
    std::vector<boundary::FaceVelocityMemory> memory(fabs.size());
    size_t differing = 0, written = 0, compared = 0, cornersDiffering = 0;
    MacGrid part(spec); // one grid over the steps, as the solver's
    for (size_t step = 0; step < regions.size(); ++step) {
        const double t0 = 1.0 + 0.02 * double(step), t1 = t0 + 0.02;
        const BoundaryList boundaries = fab::fabBoundaries(fabs, t0, t1);
        // The solver's bands as the samples (so the closed cells and the deep faces come from the
        // centres), the same for both grids.
        std::vector<fab::FabBand> nodes(fabs.size()), centres(fabs.size());
        std::vector<boundary::BoundarySamples> banded, withMemory;
        for (size_t f = 0; f < fabs.size(); ++f) {
            nodes[f].build(*boundaries[f], spec, fab::FabBand::Lattice::Nodes, {4.0 * spec.dx, 4.0 * spec.dx}, t1);
            centres[f].build(*boundaries[f], spec, fab::FabBand::Lattice::CellCentres, {4.87 * spec.dx, 4.87 * spec.dx}, t1);
            banded.push_back({&nodes[f], &centres[f], nullptr});
            withMemory.push_back({&nodes[f], &centres[f], &memory[f]});
        }
        MacGrid whole(spec);
        for (int axis = 0; axis < 3; ++axis) {
            part.openFraction()[axis].fill(0.25f);
            part.prescribed()[axis].fill(7);
            part.boundaryVelocity()[axis].fill(99.0); // the last step's region: every face must be written
        }
        boundary::rasterize(boundaries, whole, nullptr, banded);
        boundary::rasterize(boundaries, part, nullptr, withMemory, &regions[step]);
        EXPECT_EQ(part.boundaryRegion().lo, regions[step].lo);
        EXPECT_EQ(part.boundaryRegion().hi, regions[step].hi);
        for (int axis = 0; axis < 3; ++axis) {
            const CellBox faces = regions[step].faces(axis);
            for (size_t i = 0; i < whole.openFraction()[axis].count(); ++i) {
                const Vec3i f = whole.openFraction()[axis].coordinates(i);
                const float open = part.openFraction()[axis][i];
                const uint8_t prescribed = part.prescribed()[axis][i];
                const double ub = part.boundaryVelocityAt(axis, f[0], f[1], f[2]);
                if (faces.contains(f[0], f[1], f[2])) {
                    ++compared;
                    differing += open != whole.openFraction()[axis][i] || prescribed != whole.prescribed()[axis][i] ||
                                 std::bit_cast<uint64_t>(ub) != std::bit_cast<uint64_t>(whole.boundaryVelocityAt(axis, f[0], f[1], f[2]));
                } else {
                    written += open != 0.25f || prescribed != 7;
                }
            }
        }
        for (size_t n = 0; n < whole.solidPhi().count(); ++n)
            cornersDiffering += whole.solidPhi()[n] != part.solidPhi()[n] || whole.solidOwner()[n] != part.solidOwner()[n];
    }
    std::printf("%zu faces compared in %zu regions: %zu differ, %zu written outside, %zu corners differ\n", compared,
                regions.size(), differing, written, cornersDiffering);
    EXPECT_GT(compared, 20000u);
    EXPECT_EQ(differing, 0u);
    EXPECT_EQ(written, 0u);
    EXPECT_EQ(cornersDiffering, 0u);
}

TEST(FabBand, AWaveFabSeedsEachLeavingLabelOnce)
{
    // A wave FAB on its own ocean names the labels it may give up over a step
    // (FabShape::leavingMaterial): the points of the label lattice (strata half a stratum apart
    // below h = 0), moved relative to it, that its label shape holds at t0 and not at t1 (within a slack the seeding
    // then decides with the FAB itself), each by the cell its position at t0 lies in. Over every
    // cell of a grid around a window's leading corner, the pairs must be the brute-force set
    // exactly, each once, at X(l, t0) and X(l, t1): two waves in two directions with Newton
    // labels, and a steep wave (k a = 0.4, by the steepness limit; 16 cells per wavelength) with the inverse lattice,
    // whose cells over the troughs have centres without a label.
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const RigidMotion drift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {30.0, 40.0, 0.0}, {}}}, Vec3d(0.0));
    const MovingShape moving{label, drift};
    GridSpec spec; // around the box's leading corner at t = 1, (6.5, 7.5) m
    spec.resolution = {24, 24, 12};
    spec.dx = 0.05;
    spec.origin = {5.9, 6.9, -0.45};
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}};
    const auto two = std::make_shared<const ocean::WaveTrain>(waves);
    GridSpec steepSpec = spec; // 16 cells per 1 m wavelength, k a = 0.4
    steepSpec.dx = 1.0 / 16;
    steepSpec.resolution = {20, 20, 12};
    steepSpec.origin = {5.9, 6.9, -0.5};
    const auto steep = std::make_shared<const ocean::WaveTrain>(std::vector<ocean::StokesWave>{{{1, 0, 0}, 0.4 / (2 * kPi), 1.0, 0.3}});
    const Aabb steepRegion{steepSpec.origin - Vec3d(0.5), steepSpec.maxCorner() + Vec3d(0.5)};
    const auto cache = std::make_shared<const ocean::InverseCache>(steep, steepRegion, ocean::inverseLatticeSpacing(*steep, steepSpec.dx));
    for (const bool isSteep : {false, true}) {
        const LeavingCount n = isSteep ? countLeaving(steep, moving, cache, steepSpec, 1.0, 1.02) : countLeaving(two, moving, nullptr, spec, 1.0, 1.02);
        std::printf("  %s: %zu labels named, %zu by brute force (%zu leaving exactly), %zu missing, %zu cells could not say\n",
                    isSteep ? "k a = 0.4, inverse lattice" : "two waves, Newton", n.found, n.expected, n.exactlyLeaving, n.missing,
                    n.fallbacks);
        EXPECT_EQ(n.misplaced, 0u);
        EXPECT_EQ(n.duplicates, 0u);
        EXPECT_EQ(n.missing, 0u);
        EXPECT_EQ(n.found, n.expected);
        EXPECT_GT(n.exactlyLeaving, 200u);
        EXPECT_EQ(n.worst, 0.0);
        EXPECT_EQ(n.fallbacks, 0u);
    }
    // Another ocean's material, or a label shape lifted out of the water: the seeding's own.
    std::vector<std::pair<Vec3d, Vec3d>> pairs;
    const auto shape = ocean::makeWaveFabShape(two, moving);
    const fab::MaterialVelocityPtr material = ocean::makeWaveMaterial(two);
    const fab::MaterialVelocityPtr other = ocean::makeWaveMaterial(std::make_shared<const ocean::WaveTrain>(waves));
    const double stratum = 0.5 * spec.dx;
    EXPECT_FALSE(shape->leavingMaterial(*other, spec, {0, 0, 0}, stratum, 1.0, 1.02, pairs));
    const RigidMotion lift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {0.0, 0.0, 0.5}, {}}}, Vec3d(0.0));
    EXPECT_FALSE(ocean::makeWaveFabShape(two, {label, lift})->leavingMaterial(*material, spec, {0, 0, 0}, stratum, 1.0, 1.02, pairs));
    EXPECT_FALSE(fab::makeRigidFabShape({label, drift})->leavingMaterial(*material, spec, {0, 0, 0}, stratum, 1.0, 1.02, pairs));
}

TEST(FabBand, AMovingWaveWindowKeepsItsMaterialAlongTheStillSea)
{
    // A wave FAB on its own ocean skips the seeding's tiles (FabShape::keepsMaterialNear) where
    // its label shape, translating, moves along itself: the still sea's surface as the window
    // slides, away from its walls. A kept tile must hold no label the brute force finds leaving
    // (inside at t0 within the slack, not inside at t1 beyond it, its distance changed), for a
    // window turned 25 degrees about the vertical, moving along (3, 4, 0) m/s, on two waves in
    // two directions (Newton labels) and on a steep wave (k a = 0.4) with the inverse lattice;
    // and most of the tiles along the surface away from the walls must be kept.
    const ShapePtr label = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10}));
    const Quat turn = Quat::fromAxisAngle({0, 0, 1}, 25 * kPi / 180);
    const RigidMotion drift({Keyframe{0.0, {}, turn}, Keyframe{10.0, {30.0, 40.0, 0.0}, turn}}, Vec3d(0.0));
    const MovingShape moving{label, drift};
    GridSpec spec; // around the turned box's leading corner at t = 1, about (4.69, 8.65) m
    spec.resolution = {48, 48, 12};
    spec.dx = 0.05;
    spec.origin = {3.9, 7.8, -0.45};
    const auto two = std::make_shared<const ocean::WaveTrain>(
        std::vector<ocean::StokesWave>{{{1, 0, 0}, 0.12, 4.0, 0.0}, {{0.6, 0.8, 0}, 0.06, 3.0, 0.52}});
    const auto steep = std::make_shared<const ocean::WaveTrain>(std::vector<ocean::StokesWave>{{{1, 0, 0}, 0.4 / (2 * kPi), 1.0, 0.3}});
    const Aabb region{spec.origin - Vec3d(0.5), spec.maxCorner() + Vec3d(0.5)};
    const auto cache = std::make_shared<const ocean::InverseCache>(steep, region, ocean::inverseLatticeSpacing(*steep, spec.dx));
    const double t0 = 1.0, t1 = 1.02, stratum = 0.5 * spec.dx;
    for (const bool isSteep : {false, true}) {
        const ocean::OceanMapPtr ocean = isSteep ? ocean::OceanMapPtr(steep) : ocean::OceanMapPtr(two);
        const ocean::InverseCachePtr inverse = isSteep ? cache : nullptr;
        const auto shape = ocean::makeWaveFabShape(ocean, moving, inverse);
        const fab::MaterialVelocityPtr material = ocean::makeWaveMaterial(ocean, ocean::MaterialDepth::Orbital, inverse);
        shape->at(t0);
        shape->at(t1);
        // The balls of 4^3-cell tiles, as the seeding makes them for strata.
        std::vector<fab::FabShape::Ball> balls;
        for (int k = 0; k < spec.resolution[2]; k += 4)
            for (int j = 0; j < spec.resolution[1]; j += 4)
                for (int i = 0; i < spec.resolution[0]; i += 4) {
                    const Vec3d first = spec.origin + Vec3d(i, j, k) * spec.dx, last = first + Vec3d(4 * spec.dx);
                    balls.push_back({0.5 * (first + last), 0.5 * length(last - first)});
                }
        std::vector<uint8_t> kept(balls.size(), 0);
        shape->keepsMaterialNear(*material, balls, t0, t1, kept);
        // The brute-force leaving labels (as leavingMaterial's criterion), at their positions at t0.
        const RigidState s0 = drift.at(t0), s1 = drift.at(t1);
        const double slack = 0.1 * ocean->displacementBound(), reach = ocean->displacementBound() + 2 * spec.dx;
        std::vector<Vec3d> leaving;
        for (double z = -0.5 * stratum; z > spec.origin[2] - reach; z -= stratum)
            for (double y = spec.origin[1] - reach; y < spec.maxCorner()[1] + reach; y += stratum)
                for (double x = spec.origin[0] - reach; x < spec.maxCorner()[0] + reach; x += stratum) {
                    const Vec3d l(x, y, z);
                    const double d0 = moving.signedDistance(s0, l), d1 = moving.signedDistance(s1, l);
                    if (!(d0 < slack) || d1 < -slack || d0 == d1) continue;
                    leaving.push_back(ocean->position(l, t0));
                }
        size_t keptBalls = 0, wrong = 0, surfaceBalls = 0, surfaceKept = 0;
        for (size_t b = 0; b < balls.size(); ++b) {
            // Tiles across the still sea's surface (their ball reaches h = 0) at least 0.6 m from
            // the window's walls at t0: the slide along the sea's surface alone.
            const Vec3d local = drift.toLocal(s0, balls[b].centre);
            const double wall = std::max(std::abs(local[0] - 2.5), std::abs(local[1] - 2.5)) - 1.0;
            if (std::abs(balls[b].centre[2]) < balls[b].radius && std::abs(wall) > 0.6) {
                ++surfaceBalls;
                surfaceKept += kept[b];
            }
            if (!kept[b]) continue;
            ++keptBalls;
            for (const Vec3d& x : leaving) wrong += length(x - balls[b].centre) <= balls[b].radius;
        }
        std::printf("  %s: %zu of %zu tiles kept (%zu of %zu along the surface away from the walls), %zu leaving labels\n",
                    isSteep ? "k a = 0.4, inverse lattice" : "two waves, Newton", keptBalls, balls.size(), surfaceKept,
                    surfaceBalls, leaving.size());
        EXPECT_EQ(wrong, 0u);
        EXPECT_GT(leaving.size(), 1000u);
        EXPECT_GT(surfaceBalls, 20u);
        EXPECT_EQ(surfaceKept, surfaceBalls);
        EXPECT_LT(keptBalls, balls.size()); // the tiles at the walls are not
    }
    // Another ocean's material, or a label shape lifted out of the water: nothing kept.
    const auto shape = ocean::makeWaveFabShape(two, moving);
    const fab::MaterialVelocityPtr other = ocean::makeWaveMaterial(std::make_shared<const ocean::WaveTrain>(
        std::vector<ocean::StokesWave>{{{1, 0, 0}, 0.12, 4.0, 0.0}}));
    const RigidMotion lift({Keyframe{0.0, {}, {}}, Keyframe{10.0, {0.0, 0.0, 0.5}, {}}}, Vec3d(0.0));
    const fab::FabShape::Ball ball{{6.0, 9.0, 0.0}, 0.2};
    uint8_t keptOther = 1, keptLifted = 1;
    shape->keepsMaterialNear(*other, {&ball, 1}, t0, t1, {&keptOther, 1});
    ocean::makeWaveFabShape(two, {label, lift})->keepsMaterialNear(*ocean::makeWaveMaterial(two), {&ball, 1}, t0, t1, {&keptLifted, 1});
    EXPECT_EQ(keptOther, 0);
    EXPECT_EQ(keptLifted, 0);
    EXPECT_FALSE(shape->seedsFromLabels(*other, t0, t1));
    EXPECT_TRUE(shape->seedsFromLabels(*ocean::makeWaveMaterial(two), t0, t1));
}

TEST(FabBand, FarFromTheWaterATileIsCoarseAndRefinesToTheExactBand)
{
    // With a fab::NearWater, a band tile it does not touch (and that is not one plane) holds the
    // trilinear interpolation of its corners' distances: exactAt is false there and only there,
    // and a value there is within L sum_c w_c |x - c| of the distance (L the band's Lipschitz
    // safety, w_c the corners' weights). Every other point is the full build's, bit for bit;
    // when the water moves, refine makes the tiles near it exact, bit for bit again. A cube
    // turned about (1, 2, 3) with a spherical bite, and the wave-deformed window, on both
    // lattices; a quarter of the band tiles or more coarse, for 60% of the queries or fewer.
    const RigidMotion turn({Keyframe{0.0, {0.6, 0.55, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 37 * kPi / 180)}},
                           Vec3d(0.0));
    const MovingShape cube{makeDifference(makeBox(Vec3d(-0.3), Vec3d(0.3)), makeSphere({0.3, 0.3, 0.3}, 0.2)), turn};
    const RigidBoundary cubeField(cube, 0.0);
    GridSpec cubeSpec;
    cubeSpec.resolution = {80, 72, 64};
    cubeSpec.dx = 1.0 / 64;
    const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0},
                                               {{0.5, std::sqrt(0.75), 0}, 0.06, 3.0, 0.52},
                                               {{std::sqrt(0.5), -std::sqrt(0.5), 0}, 0.05, 2.5, 1.31}};
    const fab::FabShapePtr window = ocean::makeWaveFabShape(
        std::make_shared<const ocean::WaveTrain>(waves),
        MovingShape{makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10})), {}});
    const fab::BoundaryPtr windowField = window->at(0.7);
    GridSpec windowSpec;
    windowSpec.resolution = {40, 40, 22};
    windowSpec.dx = 0.125;
    windowSpec.origin = {0.0, 0.0, -2.25};
    struct Case {
        const char* name;
        const BoundaryField& field;
        GridSpec spec;
        Vec3d water, moved; ///< a cluster of particles, and where it goes
        double zMax;        ///< the bound is checked below this height
    };
    // Up to 0.5 m over the still sea, the domain's top: the map's first-order continuation
    // folds near 0.64 m for these waves (its e^{kh} continuation folded near 0.33 m, and the
    // check stopped at 0.25 m then; TheBoundaryFromTheNodeBandEqualsTheExactOne).
    const Case cases[] = {{"turned cube with a bite", cubeField, cubeSpec, {0.2, 0.3, 0.5}, {0.95, 0.85, 0.7}, 2.0},
                          {"wave window", *windowField, windowSpec, {2.5, 2.5, -0.5}, {4.5, 1.0, -0.2}, 0.5}};
    for (const Case& c : cases) {
        for (const auto lattice : {fab::FabBand::Lattice::CellCentres, fab::FabBand::Lattice::Nodes}) {
            const fab::FabBand::Width width{4.87 * c.spec.dx, 4.87 * c.spec.dx};
            const auto cluster = [&](const Vec3d& at) {
                Particles p(c.spec.origin);
                for (int n = 0; n < 27; ++n)
                    p.append(at + Vec3d(n % 3 - 1, (n / 3) % 3 - 1, n / 9 - 1) * (0.5 * c.spec.dx), Vec3d(0.0));
                return p;
            };
            fab::NearWater near, later;
            near.build(cluster(c.water), c.spec, 7);
            later.build(cluster(c.moved), c.spec, 7);
            // Within the margin (7 cells) of the cluster's cells, near; two blocks past it, not.
            for (const Vec3d& along : {Vec3d(1, 0, 0), Vec3d(0, -1, 0), Vec3d(0, 0, -1)}) {
                const Vec3d inside = c.water + along * (8.0 * c.spec.dx), beyond = c.water + along * (16.5 * c.spec.dx);
                EXPECT_TRUE(near.touches(inside, inside));
                EXPECT_FALSE(near.touches(beyond, beyond));
            }
            fab::FabBand full, banded;
            full.build(c.field, c.spec, lattice, width, 0.0);
            banded.build(c.field, c.spec, lattice, width, 0.0, &near);
            const size_t queried = banded.queries();
            const Vec3i n = full.size();
            const double offset = lattice == fab::FabBand::Lattice::Nodes ? 0.0 : 0.5;
            size_t exactDiffering = 0, coarsePoints = 0, coarseNear = 0, overBound = 0;
            double worst = 0.0, worstAtZero = 0.0;
            for (int k = 0; k < n[2]; ++k)
                for (int j = 0; j < n[1]; ++j)
                    for (int i = 0; i < n[0]; ++i) {
                        const Vec3d x = c.spec.origin + Vec3d(i + offset, j + offset, k + offset) * c.spec.dx;
                        if (banded.exactAt(i, j, k)) {
                            exactDiffering += std::bit_cast<uint64_t>(banded(i, j, k)) != std::bit_cast<uint64_t>(full(i, j, k));
                            continue;
                        }
                        ++coarsePoints;
                        coarseNear += near.touches(x, x);
                        if (x[2] > c.zMax) continue;
                        const double exact = c.field.signedDistance(x), error = std::abs(banded(i, j, k) - exact);
                        worst = std::max(worst, error);
                        if (std::abs(exact) < c.spec.dx) worstAtZero = std::max(worstAtZero, error);
                        // The tile's corners (first and last point on each axis) and x's weights.
                        const Vec3i first(i / fab::FabBand::kTile * fab::FabBand::kTile, j / fab::FabBand::kTile * fab::FabBand::kTile,
                                          k / fab::FabBand::kTile * fab::FabBand::kTile);
                        const Vec3i end = banded.tileEnd(first), ijk(i, j, k);
                        double bound = 0.0;
                        for (int corner = 0; corner < 8; ++corner) {
                            double w = 1.0;
                            Vec3d at;
                            for (int a = 0; a < 3; ++a) {
                                const int last = end[a] - 1, side = (corner >> a) & 1;
                                const double t = last == first[a] ? 0.0 : double(ijk[a] - first[a]) / double(last - first[a]);
                                w *= side ? t : 1.0 - t;
                                at[a] = side ? last : first[a];
                            }
                            bound += w * length(x - (c.spec.origin + (at + Vec3d(offset)) * c.spec.dx));
                        }
                        overBound += error > fab::FabBand::kLipschitz * bound + 1e-9 * c.spec.dx;
                    }
            const std::vector<Vec3i> tiles = banded.tilesToRefine(later);
            const size_t coarseBefore = banded.coarseTiles();
            banded.refine(c.field, tiles);
            size_t refinedDiffering = 0, nearCoarse = 0;
            for (int k = 0; k < n[2]; ++k)
                for (int j = 0; j < n[1]; ++j)
                    for (int i = 0; i < n[0]; ++i) {
                        const Vec3d x = c.spec.origin + Vec3d(i + offset, j + offset, k + offset) * c.spec.dx;
                        if (!banded.exactAt(i, j, k)) {
                            nearCoarse += later.touches(x, x);
                            continue;
                        }
                        refinedDiffering += std::bit_cast<uint64_t>(banded(i, j, k)) != std::bit_cast<uint64_t>(full(i, j, k));
                    }
            std::printf("  %s, lattice %d: %zu coarse tiles of %zu in the band, %zu queries against %zu; worst coarse error %.3f dx (%.3f dx "
                        "within a cell of the zero); %zu tiles coarse after refining\n",
                        c.name, int(lattice), coarseBefore, banded.bandTiles().size(), queried, full.queries(),
                        worst / c.spec.dx, worstAtZero / c.spec.dx, banded.coarseTiles());
            EXPECT_EQ(exactDiffering, 0u);
            EXPECT_GT(coarseBefore, banded.bandTiles().size() / 4);
            EXPECT_LT(double(queried), 0.6 * double(full.queries()));
            EXPECT_GT(coarsePoints, 0u);
            EXPECT_EQ(coarseNear, 0u);
            EXPECT_EQ(overBound, 0u);
            EXPECT_FALSE(tiles.empty());
            EXPECT_LT(banded.coarseTiles(), coarseBefore);
            EXPECT_EQ(nearCoarse, 0u);
            EXPECT_EQ(refinedDiffering, 0u);
            EXPECT_TRUE(banded.tilesToRefine(later).empty());
        }
    }
}

TEST(FabBand, WhereTheBandIsCoarseItsReadersAskTheShape)
{
    // The material set update (deletion and seeding), the damping and the surface ghosts read a
    // FAB's band, and where a tile is coarse (fab::NearWater: here none, so every tile that is
    // not one plane) they ask the shape instead. Their results must be those of full bands, bit
    // for bit: a cube turned about (2, -1, 3) with a spherical bite, moving off the axes and
    // sourcing a spinning material, 20,000 particles everywhere (inside, in the zone, beyond).
    // Without their fallbacks the deletion and the ghosts fail here; the seeding's and the
    // damping's skip tests carry slack enough (0.87 and 1.3 cells) that the coarse values
    // changed none of their decisions in this scene.
    GridSpec spec;
    spec.resolution = Vec3i(32);
    spec.dx = 1.0 / 32;
    const Quat q = Quat::fromAxisAngle(normalized(Vec3d(2, -1, 3)), 33 * kPi / 180);
    const RigidMotion move({Keyframe{0.0, {0.5, 0.5, 0.5}, q}, Keyframe{1.0, {0.8, 0.35, 0.6}, q}}, Vec3d(0.0));
    fab::Fab fab;
    fab.shape = fab::makeRigidFabShape({makeDifference(makeBox(Vec3d(-0.2), Vec3d(0.2)), makeSphere({0.2, 0.2, 0.2}, 0.12)), move});
    fab.material = fab::makeRigidVelocity(Vec3d(0.6, -0.4, 0.3), Vec3d(0.5, -1.0, 2.0), {0.5, 0.5, 0.5});
    fab.damping = {4 * spec.dx, 6.0, fab::DampingProfile::Quadratic};
    const std::vector<fab::Fab> fabs{fab};
    const double t = 0.1, dt = 0.01, w = 6 * spec.dx;
    Particles seeded;
    seeded.setHasAffine(true);
    uint32_t state = 4242;
    const auto next = [&] { return (state = state * 1664525u + 1013904223u) / 4294967296.0; };
    for (int n = 0; n < 20000; ++n)
        seeded.append({next(), next(), next()}, {next() - 0.5, next() - 0.5, next() - 0.5}, Mat3d());
    const fab::NearWater nowhere = [&] {
        fab::NearWater near;
        near.build(Particles(), spec, 7);
        return near;
    }();
    fab::FabBand full0, full1, coarse0, coarse1;
    const auto shape0 = fab.shape->at(t), shape1 = fab.shape->at(t + dt);
    full0.build(*shape0, spec, fab::FabBand::Lattice::CellCentres, {w, w}, t);
    full1.build(*shape1, spec, fab::FabBand::Lattice::CellCentres, {w, w}, t + dt);
    coarse0.build(*shape0, spec, fab::FabBand::Lattice::CellCentres, {w, w}, t, &nowhere);
    coarse1.build(*shape1, spec, fab::FabBand::Lattice::CellCentres, {w, w}, t + dt, &nowhere);
    EXPECT_GT(coarse0.coarseTiles(), coarse0.bandTiles().size() / 4);
    EXPECT_GT(coarse1.coarseTiles(), coarse1.bandTiles().size() / 4);
    const auto same = [](const Particles& a, const Particles& b) {
        if (a.size() != b.size()) return false;
        for (size_t p = 0; p < a.size(); ++p)
            if (a.position(p) != b.position(p) || a.velocity(p) != b.velocity(p)) return false;
        return true;
    };
    // The material set update: the deletion at t + dt, the seeding from the band at t.
    fab::SeedingSettings seeding;
    seeding.withAffine = true;
    Particles viaFull = seeded, viaCoarse = seeded;
    const fab::MaterialSetReport a = fab::updateMaterialSet(viaFull, fabs, std::nullopt, spec, {}, seeding, {&full0}, {&full1}, t, dt);
    const fab::MaterialSetReport b =
        fab::updateMaterialSet(viaCoarse, fabs, std::nullopt, spec, {}, seeding, {&coarse0}, {&coarse1}, t, dt);
    std::printf("  material set: %zu deleted, %zu seeded; coarse tiles %zu of %zu\n", a.deleted(), a.seeded(),
                coarse0.coarseTiles(), coarse0.bandTiles().size());
    EXPECT_GT(a.deleted(), 1000u);
    EXPECT_GT(a.seeded(), 100u);
    EXPECT_EQ(a.deleted(), b.deleted());
    EXPECT_EQ(a.seeded(), b.seeded());
    EXPECT_TRUE(same(viaFull, viaCoarse));
    // The damping, from the band at t + dt, in a zone of 1 and of 4 cells.
    size_t damped = 0;
    for (const double cells : {1.0, 4.0}) {
        std::vector<fab::Fab> zoned = fabs;
        zoned[0].damping.width = cells * spec.dx;
        Particles dampedFull = seeded, dampedCoarse = seeded;
        fab::DampingScratch scratchFull, scratchCoarse;
        const fab::FabBands bandsFull{&full1}, bandsCoarse{&coarse1};
        fab::applyDamping(dampedFull, zoned, spec, t + dt, dt, scratchFull, &bandsFull);
        fab::applyDamping(dampedCoarse, zoned, spec, t + dt, dt, scratchCoarse, &bandsCoarse);
        for (size_t p = 0; p < seeded.size(); ++p) damped += dampedFull.velocity(p) != seeded.velocity(p);
        EXPECT_TRUE(same(dampedFull, dampedCoarse)) << cells << " cells";
    }
    EXPECT_GT(damped, 1000u);
    // The surface ghosts, from the band at t, in every cell.
    Array3<uint8_t> wanted(spec.resolution, 1);
    Particles ghostsFull, ghostsCoarse;
    fab::appendSurfaceGhosts(ghostsFull, fabs, t, spec, 8, 3 * spec.dx, wanted, {&full0});
    fab::appendSurfaceGhosts(ghostsCoarse, fabs, t, spec, 8, 3 * spec.dx, wanted, {&coarse0});
    std::printf("  %zu damped, %zu ghosts\n", damped, ghostsFull.size());
    EXPECT_GT(ghostsFull.size(), 10000u);
    EXPECT_TRUE(same(ghostsFull, ghostsCoarse));
}

TEST(FabBand, SurfaceGhostsSkipOnlyQueriesNotPoints)
{
    // appendSurfaceGhosts asks no point of a cell whose centre is surely inside the ghost layer
    // (by the bands' Lipschitz safety and the farthest its points lie from the centre). The
    // ghosts must be exactly those of asking every point: for a cube turned about a general
    // axis, at a cube count of points per cell (strata) and at counts that are not cubes
    // (points anywhere in the cell: a shortcut sized for strata would keep points outside).
    GridSpec spec;
    spec.resolution = {40, 36, 32};
    spec.dx = 1.0 / 32;
    const RigidMotion turn({Keyframe{0.0, {0.62, 0.56, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(1, -2, 2)), 41 * kPi / 180)}},
                           Vec3d(0.0));
    fab::Fab f;
    f.shape = fab::makeRigidFabShape({makeBox(Vec3d(-0.25), Vec3d(0.25)), turn});
    f.material = fab::makeConstantVelocity(Vec3d(0.0));
    const fab::BoundaryPtr shape = f.shape->at(0.0);
    const double depth = 3.0 * spec.dx;
    fab::FabBand band;
    band.build(*shape, spec, fab::FabBand::Lattice::CellCentres, {depth + 0.87 * spec.dx, 0.87 * spec.dx}, 0.0);
    const Array3<uint8_t> wanted(spec.resolution, 1);
    for (const int count : {8, 2, 4, 27}) {
        Particles ghosts;
        fab::appendSurfaceGhosts(ghosts, {f}, 0.0, spec, count, depth, wanted, {&band});
        std::vector<std::array<double, 3>> got, expected;
        for (size_t p = 0; p < ghosts.size(); ++p) {
            const Vec3d x = ghosts.position(p);
            got.push_back({x[0], x[1], x[2]});
        }
        for (int k = 0; k < spec.resolution[2]; ++k)
            for (int j = 0; j < spec.resolution[1]; ++j)
                for (int i = 0; i < spec.resolution[0]; ++i)
                    forEachStratumPoint(spec, {i, j, k}, count, 0, 0.0, Vec3d(0.0), [&](const Vec3d& x) {
                        const double d = shape->signedDistance(x);
                        if (d < 0.0 && d >= -depth) {
                            const Vec3d stored = widen(narrow(x)); // as Particles keeps it (origin 0)
                            expected.push_back({stored[0], stored[1], stored[2]});
                        }
                    });
        std::sort(got.begin(), got.end());
        std::sort(expected.begin(), expected.end());
        std::printf("%d points per cell: %zu ghosts, %zu by asking every point\n", count, got.size(), expected.size());
        EXPECT_GT(expected.size(), 1000u);
        EXPECT_EQ(got, expected) << count << " points per cell";
    }
}

TEST(FabBand, TheBoundaryFromTheNodeBandEqualsTheExactOne)
{
    // The solver's node band (4 cells each side, Simulation::advance) against exact distances at
    // every node: the face fractions, face velocities, closed faces and closed-face velocities
    // rasterised from it are the same bit for bit, for a turned cube with a bite and for a
    // wave-deformed window, and the nodes within 2 dx hold their exact distance. (Those readers
    // use a node only within sqrt 3 dx of the zero, but at a band of 2 dx a node of the wave
    // window 1.5 dx above the sea held a bound: there the first-order distance is steeper than
    // the band's 1.5-Lipschitz safety.)
    const auto compare = [](const std::vector<fab::Fab>& fabs, const GridSpec& spec, double t, double zMax) {
        const BoundaryList boundaries = fab::fabBoundaries(fabs, t, t);
        std::vector<fab::FabBand> nodes(fabs.size()), centres(fabs.size());
        std::vector<boundary::BoundarySamples> samples;
        for (size_t f = 0; f < fabs.size(); ++f) {
            nodes[f].build(*boundaries[f], spec, fab::FabBand::Lattice::Nodes, {4.0 * spec.dx, 4.0 * spec.dx}, t);
            centres[f].build(*boundaries[f], spec, fab::FabBand::Lattice::CellCentres, {4.87 * spec.dx, 4.87 * spec.dx}, t);
            samples.push_back({&nodes[f], &centres[f]});
        }
        MacGrid banded(spec), exact(spec);
        boundary::rasterize(boundaries, banded, nullptr, samples);
        boundary::rasterize(boundaries, exact, nullptr, {});
        size_t partial = 0, differing = 0;
        for (int axis = 0; axis < 3; ++axis) {
            const auto& a = banded.openFraction()[axis];
            const auto& b = exact.openFraction()[axis];
            for (size_t i = 0; i < a.count(); ++i) {
                partial += b[i] > 0.0f && b[i] < 1.0f;
                // A prescribed face between two cells deeper than kPrescribedDepth in the centre band keeps a
                // zero velocity (nothing reads it); the exact path samples every one.
                const Vec3i f = a.coordinates(i);
                Vec3i lo = f;
                lo[axis] -= 1;
                const bool deep = banded.prescribed()[axis][i] && lo[axis] >= 0 && f[axis] < spec.resolution[axis] &&
                                  centres[0](lo[0], lo[1], lo[2]) < -boundary::kPrescribedDepth * spec.dx &&
                                  centres[0](f[0], f[1], f[2]) < -boundary::kPrescribedDepth * spec.dx;
                differing += a[i] != b[i] || banded.prescribed()[axis][i] != exact.prescribed()[axis][i] ||
                             (!deep && banded.boundaryVelocityAt(axis, f[0], f[1], f[2]) != exact.boundaryVelocityAt(axis, f[0], f[1], f[2]));
            }
        }
        size_t nearDiffering = 0, wrongSign = 0;
        for (size_t i = 0; i < exact.solidPhi().count(); ++i) {
            if (spec.origin[2] + exact.solidPhi().coordinates(i)[2] * spec.dx > zMax) continue;
            const double a = banded.solidPhi()[i], b = exact.solidPhi()[i];
            nearDiffering += std::abs(b) < 2.0 * spec.dx && a != b;
            wrongSign += (a < 0.0) != (b < 0.0);
        }
        std::printf("  %zu partly open faces, %zu faces differing, %zu near nodes differing, %zu signs\n", partial, differing,
                    nearDiffering, wrongSign);
        EXPECT_GT(partial, 500u);
        EXPECT_EQ(differing, 0u);
        EXPECT_EQ(nearDiffering, 0u);
        EXPECT_EQ(wrongSign, 0u);
    };
    {
        GridSpec spec;
        spec.resolution = {48, 44, 40};
        spec.dx = 1.0 / 40;
        const RigidMotion turn({Keyframe{0.0, {0.6, 0.55, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 37 * kPi / 180)},
                                Keyframe{1.0, {0.7, 0.5, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 57 * kPi / 180)}},
                               Vec3d(0.0));
        fab::Fab f;
        f.shape = fab::makeRigidFabShape({makeDifference(makeBox(Vec3d(-0.3), Vec3d(0.3)), makeSphere({0.3, 0.3, 0.3}, 0.2)), turn});
        f.material = fab::makeRigidVelocity({0.4, -0.2, 0.1}, {0.5, 1.0, -0.7}, Vec3d(0.6, 0.55, 0.5));
        compare({f}, spec, 0.3, 1e9);
    }
    {
        const std::vector<ocean::StokesWave> waves{{{1, 0, 0}, 0.12, 4.0, 0.0},
                                                   {{0.5, std::sqrt(0.75), 0}, 0.06, 3.0, 0.52},
                                                   {{std::sqrt(0.5), -std::sqrt(0.5), 0}, 0.05, 2.5, 1.31}};
        auto train = std::make_shared<const ocean::WaveTrain>(waves);
        const MovingShape label{makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.5, 1.5, -10}, {3.5, 3.5, 10})), {}};
        fab::Fab f;
        f.shape = ocean::makeWaveFabShape(train, label);
        f.material = fab::makeConstantVelocity({0, 0, 0}); // the boundary's geometry is what is compared
        GridSpec spec;
        spec.resolution = {40, 40, 22};
        spec.dx = 0.125;
        spec.origin = {0.0, 0.0, -2.25};
        // Nodes up to 0.5 m above the still level, the domain's top: the map's first-order
        // continuation folds near 0.64 m for these waves (its e^{kh} continuation folded near
        // 0.33 m, and the comparison stopped at 0.25 m then;
        // FabBand.WaveDeformedShapeIsExactInTheBandWithTheRightSignBeyond).
        compare({f}, spec, 0.7, 0.5);
    }
}

TEST(FabBand, ARebuiltBandEqualsAFreshOneWhereItsPlaneTilesAreKept)
{
    // A lake minus a window, sliding along its own surface (x and y) over tiles that go from the
    // lake's plane to the window's walls or its inside and back, then sinking (z), and a wider
    // band at the end: a band rebuilt in place keeps the tiles whose plane and reach did not
    // change and must hold exactly the values of a band built from nothing at every instant, on
    // both lattices.
    GridSpec spec;
    spec.resolution = {80, 40, 16};
    spec.dx = 1.0 / 16;
    // The window 32 x 24 cells: its middle lies farther from its walls than the band reaches.
    const ShapePtr lake = makeDifference(makeIntersection({makeBox(Vec3d(-10.0), Vec3d(10.0)), makeHalfSpace({0, 0, 0.5}, {0, 0, 1})}),
                                         makeBox({-1, -0.75, -1}, {1, 0.75, 5}));
    const RigidMotion slide({Keyframe{0.0, {1.0, 1.2, 0.0}, Quat()}, Keyframe{1.0, {4.4, 1.25, 0.0}, Quat()},
                             Keyframe{2.0, {4.6, 1.3, -0.13}, Quat()}},
                            Vec3d(0.0));
    const MovingShape moving{lake, slide};
    const fab::FabBand::Width width{4.87 * spec.dx, 2.87 * spec.dx}, wider{5.87 * spec.dx, 2.87 * spec.dx};
    for (const auto lattice : {fab::FabBand::Lattice::CellCentres, fab::FabBand::Lattice::Nodes}) {
        fab::FabBand kept;
        size_t differing = 0, compared = 0, keptTiles = 0;
        // Steps of 0.5 jump tiles from the lake's plane to the window's middle and back (x = 2.6:
        // plane, far inside the window, plane); 0.3 and 0.7 pass them by the window's walls.
        const std::vector<double> times{0.0, 0.02, 0.04, 0.5, 0.52, 1.0, 1.02, 0.3, 0.7, 1.5, 1.52, 2.0, 2.0};
        for (size_t s = 0; s < times.size(); ++s) {
            const double t = times[s];
            const RigidBoundary field(moving, t);
            const fab::FabBand::Width w = s + 1 == times.size() ? wider : width; // the last: the reach changes
            kept.build(field, spec, lattice, w, t);
            keptTiles += kept.keptTiles();
            fab::FabBand fresh;
            fresh.build(field, spec, lattice, w, t);
            EXPECT_EQ(fresh.keptTiles(), 0u);
            const Vec3i n = kept.size();
            ASSERT_EQ(n, fresh.size());
            for (int k = 0; k < n[2]; ++k)
                for (int j = 0; j < n[1]; ++j)
                    for (int i = 0; i < n[0]; ++i) {
                        ++compared;
                        differing += std::bit_cast<uint64_t>(kept(i, j, k)) != std::bit_cast<uint64_t>(fresh(i, j, k));
                    }
            EXPECT_EQ(kept.bandTiles(), fresh.bandTiles());
        }
        EXPECT_EQ(differing, 0u) << "lattice " << int(lattice) << ", of " << compared;
        EXPECT_GT(keptTiles, 100u) << "lattice " << int(lattice); // the skip is taken
    }
}

TEST(FabBand, ItsRowsAndTheUnionReadItsPointsAndItHoldsItsBandNotTheLattice)
{
    // A lake minus a turned window: tiles that hold a bound, one plane (clamped near the window's
    // walls or not), and queried or bounded values. The row reads and the union must give every
    // point's value bit for bit. The same lake on a lattice four times larger (the same window)
    // adds lake surface only, one plane: the band's memory must grow by the tile table's share
    // alone, not by the 8 bytes a point a lattice of doubles held.
    const Quat turn = Quat::fromAxisAngle(normalized(Vec3d(1, 2, 5)), 0.4);
    const ShapePtr lake = makeDifference(makeIntersection({makeBox(Vec3d(-20.0), Vec3d(20.0)), makeHalfSpace({0, 0, 0.53}, {0, 0, 1})}),
                                         makeBox({-0.6, -0.5, -1}, {0.6, 0.5, 5}));
    const MovingShape moving{lake, RigidMotion({Keyframe{0.0, {2.0, 1.5, 0.0}, turn}}, Vec3d(0.0))};
    const RigidBoundary field(moving, 0.0);
    for (const auto lattice : {fab::FabBand::Lattice::CellCentres, fab::FabBand::Lattice::Nodes}) {
        size_t bytes[2] = {}, points[2] = {};
        for (int large = 0; large < 2; ++large) {
            GridSpec spec;
            spec.resolution = large ? Vec3i(192, 96, 18) : Vec3i(96, 48, 18); // partial tiles at the far ends
            spec.dx = 1.0 / 16;
            fab::FabBand band;
            const fab::FabBand::Width width{4.87 * spec.dx, 2.87 * spec.dx};
            band.build(field, spec, lattice, width, 0.0);
            const Vec3i n = band.size();
            size_t differing = 0;
            // The values the dense lattice stored in a plane tile, as its build wrote them: the
            // plane's distance, clamped to +-(radius - |x - centre|) where the ball's edge may
            // come within the reach; every band tile whose ball holds one plane is such a tile.
            const double reach = std::max(width.inside, width.outside) + 0.5 * spec.dx;
            const double offset = lattice == fab::FabBand::Lattice::Nodes ? 0.0 : 0.5;
            const auto at = [&](int i, int j, int k) { return spec.origin + Vec3d(i + offset, j + offset, k + offset) * spec.dx; };
            size_t planeTiles = 0, planePoints = 0, clamped = 0, fromTheDense = 0;
            for (const Vec3i& first : band.bandTiles()) {
                const Vec3i end = band.tileEnd(first);
                const Vec3d lo = at(first[0], first[1], first[2]), hi = at(end[0] - 1, end[1] - 1, end[2] - 1);
                const Vec3d centre = 0.5 * (lo + hi);
                const double halfDiagonal = 0.5 * length(hi - lo), radius = halfDiagonal + reach;
                const LocalForm form = field.localForm(centre, radius);
                if (form.kind != LocalForm::Kind::Plane) continue;
                ++planeTiles;
                const bool clamp = std::abs(dot(centre, form.normal) - form.offset) + halfDiagonal >= 0.999 * reach;
                for (int k = first[2]; k < end[2]; ++k)
                    for (int j = first[1]; j < end[1]; ++j)
                        for (int i = first[0]; i < end[0]; ++i) {
                            const Vec3d x = at(i, j, k);
                            const double d = dot(x, form.normal) - form.offset, g = radius - length(x - centre);
                            const double dense = clamp ? std::clamp(d, -g, g) : d;
                            ++planePoints;
                            clamped += dense != d;
                            fromTheDense += std::bit_cast<uint64_t>(dense) != std::bit_cast<uint64_t>(band(i, j, k));
                        }
            }
            EXPECT_EQ(fromTheDense, 0u) << "lattice " << int(lattice) << ", large " << large << ", of " << planePoints;
            EXPECT_GT(planeTiles, band.bandTiles().size() / 2) << "lattice " << int(lattice); // mostly the lake's plane
            EXPECT_GT(clamped, 100u) << "lattice " << int(lattice); // the clamp is met
            std::vector<double> row(static_cast<size_t>(n[0]));
            Array3<double> lowered(n, 0.25);
            band.lowerTo(lowered);
            for (int k = 0; k < n[2]; ++k)
                for (int j = 0; j < n[1]; ++j) {
                    // The whole row, and a part that starts and ends inside tiles.
                    band.readRow(j, k, 0, n[0], row.data());
                    for (int i = 0; i < n[0]; ++i) {
                        ++points[large];
                        differing += std::bit_cast<uint64_t>(row[size_t(i)]) != std::bit_cast<uint64_t>(band(i, j, k));
                        differing += std::bit_cast<uint64_t>(lowered(i, j, k)) != std::bit_cast<uint64_t>(std::min(0.25, band(i, j, k)));
                    }
                    band.readRow(j, k, 5, n[0] - 3, row.data());
                    for (int i = 5; i < n[0] - 3; ++i)
                        differing += std::bit_cast<uint64_t>(row[size_t(i - 5)]) != std::bit_cast<uint64_t>(band(i, j, k));
                }
            EXPECT_EQ(differing, 0u) << "lattice " << int(lattice) << ", large " << large << ", of " << points[large];
            EXPECT_GT(band.bandTiles().size(), large ? 1000u : 250u) << "lattice " << int(lattice); // the plane crosses it
            bytes[large] = band.bytes();
        }
        const double perAddedPoint = double(bytes[1] - bytes[0]) / double(points[1] - points[0]);
        std::printf("lattice %d: %zu points %zu bytes, %zu points %zu bytes: %.3f bytes per added point\n", int(lattice),
                    points[0], bytes[0], points[1], bytes[1], perAddedPoint);
        EXPECT_LT(perAddedPoint, 1.5) << "lattice " << int(lattice) << ": " << bytes[0] << " -> " << bytes[1] << " bytes";
        EXPECT_LT(double(bytes[1]), 0.25 * 8.0 * double(points[1])) << "lattice " << int(lattice);
    }
}
