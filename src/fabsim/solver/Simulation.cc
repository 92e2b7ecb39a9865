/// @brief The time step as a list of stages [SS17 Fig. 5], and CFL sub-stepping.
#include "fabsim/solver/Simulation.h"

#include "fabsim/core/Allocator.h"
#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Advection.h"
#include "fabsim/solver/Boundary.h"
#include "fabsim/solver/Extrapolation.h"
#include "fabsim/solver/Forces.h"

#include <bit>

namespace fabsim {

Simulation::Simulation(SimulationParams params, std::vector<KinematicSolid> solids, std::vector<fab::Fab> fabs,
                       std::optional<Aabb> killBox)
    : mParams(std::move(params)), mSolids(std::move(solids)), mFabs(std::move(fabs)), mKillBox(killBox),
      mParticles(mParams.grid.origin), mGrid(mParams.grid), mSurfaceParticles(mParams.grid.origin),
      mBands(mFabs.size())
{
    reuseFreedMemoryAcrossSteps();
    mParticles.setHasAffine(transfer::carriesAffine(mParams.transfer));
    mParams.surface.particlesPerCell = mParams.seeding.particlesPerCell;
}

BoundaryList Simulation::solidsAt(double t) const
{
    BoundaryList list;
    list.reserve(mSolids.size());
    for (const KinematicSolid& s : mSolids) list.push_back(std::make_shared<RigidBoundary>(s.shape, t));
    return list;
}

void Simulation::restore(const SimulationState& state, Particles particles)
{
    // A state from a scheme with C (APIC, FLIP with `flipAffine`) restored without it drops C; the
    // other way round C starts at zero, so the first step transfers as classic FLIP/PIC. (Through
    // the API: `fabsim run --resume` refuses a changed scene before it gets here.)
    if (particles.hasAffine() != mParticles.hasAffine()) particles.setHasAffine(mParticles.hasAffine());
    mParticles = std::move(particles);
    mParticles.setOrigin(mParams.grid.origin);
    mTime = state.time;
    mStep = state.step;
    mVolumePerParticle = state.volumePerParticle;
    mVolumeErrorIntegral = state.volumeErrorIntegral;
    mRecentSpeeds = state.recentSpeeds;
    mBoundaryRasterised = false;
    mSurfaceSource = {};
    mSurfaceShifts.clear();
    for (Bands& b : mBands) b = Bands();
    mNearWaterValid = false;
    for (boundary::FaceVelocityMemory& m : mFaceMemory) m = {};
}

fab::FabBands Simulation::refreshBands(BandSlot slot, double t, const std::vector<fab::FabBand::Width>& width,
                                       StageTimes* times)
{
    const fab::FabBand::Lattice lattice =
        slot == BandSlot::EndNodes ? fab::FabBand::Lattice::Nodes : fab::FabBand::Lattice::CellCentres;
    fab::FabBands bands;
    for (size_t f = 0; f < mFabs.size(); ++f) {
        Bands& all = mBands[f];
        fab::FabBand& b = slot == BandSlot::Start ? all.start : slot == BandSlot::End ? all.end : all.endNodes;
        bands.push_back(&b);
        // A FAB that never moves is built once, so exact everywhere: the water may come near any
        // part of it later. A moving one is exact near the water, and made so where the water
        // has come near since it was built (the last step's end is this step's start).
        const bool isStatic = mFabs[f].shape->isStatic();
        const fab::NearWater* near = isStatic ? nullptr : nearWater();
        if (b.covers(lattice, width[f], t) || (isStatic && b.covers(lattice, width[f], b.time()))) {
            if (isStatic) b.retime(t);
            if (near)
                if (const std::vector<Vec3i> tiles = b.tilesToRefine(*near); !tiles.empty()) {
                    ScopedStageTimer timer(times, Stage::FabBands);
                    b.refine(*mFabs[f].shape->at(t), tiles);
                }
            continue;
        }
        ScopedStageTimer timer(times, Stage::FabBands);
        b.build(*mFabs[f].shape->at(t), mParams.grid, lattice, width[f], t, near);
    }
    return bands;
}

size_t Simulation::coarseBandTiles() const
{
    size_t n = 0;
    for (const Bands& b : mBands) n += b.start.coarseTiles() + b.end.coarseTiles() + b.endNodes.coarseTiles();
    return n;
}

const fab::NearWater* Simulation::nearWater()
{
    if (mParams.fabExactFarField) return nullptr;
    if (mNearWaterValid) return &mNearWater;
    mNearWater.build(mParticles, mParams.grid, surface::kernelCells(mParams.surface) + extrapolationLayers() + 2, mExactBoxes);
    mNearWaterValid = true;
    return &mNearWater;
}

fab::FabBand::Width Simulation::surfaceWidth() const
{
    // Inside: the ghosts' depth, and the closed faces' (boundary::kPrescribedDepth). Outside:
    // the union's min(phi, d) keeps phi wherever d > R, and the deletion test and the ghosts
    // read no value above one cell.
    const double dx = mParams.grid.dx;
    return {std::max(ghostDepth(), boundary::kPrescribedDepth * dx) + 0.87 * dx,
            std::max(mParams.surface.kernelRadius, 1.0) * dx + 0.87 * dx};
}

fab::FabBands Simulation::ghostBands(StageTimes* times)
{
    return refreshBands(BandSlot::Start, mTime, std::vector<fab::FabBand::Width>(mFabs.size(), surfaceWidth()), times);
}

size_t Simulation::addLiquid(const Shape& shape, const Vec3d& velocity)
{
    return seeding::seedShape(mParticles, mParams.grid, shape, velocity, solidsAt(mTime), mParams.seeding, mTime);
}

size_t Simulation::addLiquid(const Shape& shape, const fab::MaterialVelocity& velocity)
{
    const size_t first = mParticles.size();
    const size_t added = addLiquid(shape, Vec3d(0.0));
    const double h = 0.25 * mParams.grid.dx;
    parallelFor(first, mParticles.size(), [&](size_t p) {
        const Vec3d x = mParticles.position(p);
        mParticles.setVelocity(p, velocity.velocity(x, mTime));
        if (mParticles.hasAffine()) mParticles.setAffine(p, velocity.gradient(x, mTime, h));
    }, 4096);
    return added;
}

StepReport Simulation::advance(double dt)
{
    StepReport report;
    report.dt = dt;
    StageTimes* times = &mTimes;
    const double tEnd = mTime + dt;
    const int layers = extrapolationLayers();
    {
        // FAB shapes at the step's ends (level-set sequences build them here, SS17 Sec. 4.3; the
        // shape at tEnd is the next step's shape at its start; a wave FAB makes its inverse
        // lattice at its first query instead).
        ScopedStageTimer timer(times, Stage::FabShapes);
        for (const fab::Fab& f : mFabs) {
            f.shape->at(mTime);
            f.shape->at(tEnd);
        }
    }
    mNearWaterValid = false; // the particles may have moved since (a Python view): found afresh
    const BoundaryList solids = solidsAt(tEnd);
    BoundaryList boundaries = solids;
    for (const auto& f : fab::fabBoundaries(mFabs, mTime, tEnd)) boundaries.push_back(f);
    // Each FAB's distance near its surface, once per step for every stage that reads it: cell
    // centres at t (surface ghosts, union, seeding) and t + dt (deletion, closed cells), nodes at
    // t + dt (face fractions). The end of this step is the start of the next.
    const double dx = mParams.grid.dx;
    // Nodes (solidPhi): the face fractions and the closed faces' normals read a node's value only
    // where the zero crosses a face or cell it is a corner of (within sqrt 3 dx of it), but the
    // density correction's filled density picks its axis from the corners of a cell up to
    // 2 sqrt 3 dx from a FAB's zero (DensityCorrection.cc), so 4 dx on both sides (3 dx was
    // tried: bench/RESULTS.md, issue #8).
    std::vector<fab::FabBand::Width> centreWidth(mFabs.size(), surfaceWidth()), nodeWidth(mFabs.size(), {4.0 * dx, 4.0 * dx});
    for (size_t f = 0; f < mFabs.size(); ++f) {
        // Where material crosses the FAB's surface, the seeding band on both sides (candidates
        // just outside are followed in sub-steps), with a cell of headroom so that a slightly
        // longer step next time does not rebuild it. Where none does (a wave window at rest in
        // label space) nothing is seeded, and outside the surface's width is enough; so too
        // where the shape seeds from its material's labels (a moving wave window: its air
        // never enters, and no cell farther out than the surface's width holds a point inside).
        const fab::SeedingReach reach = fab::seedingReach(mFabs[f], mParams.grid, mParams.seeding.particlesPerCell, mTime, dt);
        if (reach.relative > 0.0) {
            const double w = std::max(ghostDepth(), reach.band) + 1.87 * dx;
            centreWidth[f] = {w, reach.fromLabels ? centreWidth[f].outside : w};
        }
    }
    const fab::FabBands bandsStart = refreshBands(BandSlot::Start, mTime, centreWidth, times);
    const fab::FabBands bandsEnd = refreshBands(BandSlot::End, tEnd, centreWidth, times);
    const fab::FabBands nodesEnd = refreshBands(BandSlot::EndNodes, tEnd, nodeWidth, times);

    // updateSurface sorted these particles and built their surface at this time: then the sort
    // and the surface are reused (a stable sort of sorted particles changes nothing).
    bool reuse = false;
    {
        ScopedStageTimer timer(times, Stage::Sort);
        reuse = mSurfaceSource.valid && mSurfaceSource.time == mTime && mSurfaceSource.positions == positionFingerprint();
        mSurfaceSource.valid = false;
        if (!reuse) mParticles.sortByCell(mParams.grid, mCellStart);
    }
    transfer::particlesToGrid(mParticles, mCellStart, mGrid, mParams.transfer, times);
    extrapolation::extrapolateVelocity(mGrid, 2, times);
    if (mParams.transfer.scheme == transfer::Scheme::Flip)
        mGrid.transferredVelocity() = mGrid.velocity(); // u* before forces, for the FLIP increment
    forces::applyGravity(mGrid, mParams.gravity, dt, times);
    if (reuse) {
        ScopedStageTimer timer(times, Stage::Surface);
        mGrid.liquidPhi() = mParticlePhi;
    } else {
        buildSurface(times);
    }
    double divergence = 0.0; // the volume controller's, measured on the simulated liquid only
    {
        ScopedStageTimer timer(times, Stage::Surface); // it integrates the surface just built
        divergence = volumeControlDivergence(dt);
    }
    {
        ScopedStageTimer timer(times, Stage::FabSurface);
        fab::uniteWithFabs(bandsStart, mGrid);
    }
    // Boundary value solve [SS17 Fig. 5 step 3]: solids impose their shape velocity, FABs their
    // material velocity, FAB distances from their bands. Static solids and FABs are rasterised once.
    bool moving = false;
    for (const KinematicSolid& s : mSolids) moving = moving || !s.shape.motion.isStatic();
    for (const fab::Fab& f : mFabs) moving = moving || !f.isStatic();
    if (moving || !mBoundaryRasterised) {
        std::vector<boundary::BoundarySamples> samples(solids.size());
        mFaceMemory.resize(mFabs.size());
        for (size_t f = 0; f < mFabs.size(); ++f)
            samples.push_back({nodesEnd[f], bandsEnd[f], &mFaceMemory[f]});
        // A moving scene's faces where this step reads them: near the particles (a window in a
        // large domain, or in a lake covering it, pays for its water here, not for the box). A
        // static one's everywhere, once.
        const Vec3i res = mParams.grid.resolution;
        const CellBox region = moving && !mParams.boundaryFarField ? particleBox(mCellStart, res, boundaryReach())
                                                                   : CellBox::whole(res);
        boundary::rasterize(boundaries, mGrid, times, samples, &region);
    }
    mBoundaryRasterised = true;
    report.pressure = projection::makeIncompressible(mGrid, dt, mParams.pressure, mPressureSolver, mPoisson, divergence,
                                                     times);
    // Positions only, on the pressure solve's liquid and matrix while the cell sort still holds.
    report.density = density::correctPositions(mParticles, mCellStart, mGrid, mPoisson, mPressureSolver, solids,
                                               mParams.seeding.particlesPerCell, mParams.pressure.minTheta,
                                               mParams.density, times);
    extrapolation::extrapolateVelocity(mGrid, layers, times);
    extrapolation::applyBoundaryVelocity(mGrid, times);
    transfer::gridToParticles(mGrid, mParticles, mParams.transfer, times);
    {
        ScopedStageTimer timer(times, Stage::FabDamping);
        fab::applyDamping(mParticles, mFabs, mParams.grid, tEnd, dt, mDamping, &bandsEnd);
    }
    advection::moveParticles(mParticles, mGrid, solids, dt, times);
    separation::separateParticles(mParticles, mParams.grid, solids, mParams.seeding.particlesPerCell,
                                  mParams.separation, times);
    {
        // Material set update [SS17 Fig. 5 step 6]: FAB deletion and seeding, kill box.
        ScopedStageTimer timer(times, Stage::MaterialSet);
        fab::SeedingSettings seeding;
        seeding.particlesPerCell = mParams.seeding.particlesPerCell;
        seeding.fluxSubsteps = mParams.fabFluxSubsteps;
        seeding.withAffine = mParticles.hasAffine();
        seeding.liquidPhi = &mGrid.liquidPhi();
        report.fabs = fab::updateMaterialSet(mParticles, mFabs, mKillBox, mParams.grid, solids, seeding, bandsStart,
                                             bandsEnd, mTime, dt);
        report.seeded += report.fabs.seeded();
        report.deleted += report.fabs.deleted();
    }
    const reseeding::Report counts =
        reseeding::adjustParticleCount(mParticles, mGrid, mParams.seeding, mStep, tEnd, mParams.reseeding, times);
    report.seeded += counts.added;
    report.deleted += counts.removed;
    for (Bands& b : mBands) std::swap(b.start, b.end); // this step's end starts the next
    mTime = tEnd;
    ++mStep;
    return report;
}

double Simulation::volumeControlDivergence(double dt)
{
    // With FABs the liquid's volume changes by design (sources, sinks), and the particle-built
    // surface meets the FAB material at a seam whose volume per particle is not that of the bulk.
    if (!mParams.volumeControl || mParticles.empty() || !mFabs.empty()) return 0.0;
    const double volume = surface::liquidVolume(mGrid);
    if (mVolumePerParticle == 0.0) mVolumePerParticle = volume / double(mParticles.size());
    const double target = mVolumePerParticle * double(mParticles.size());
    if (target <= 0.0) return 0.0;
    // PI controller shaped as in [Kim et al. 2007, eq. 9], k_p = 2.3 / (n dt), k_i = (k_p / 8.7)^2;
    // they use n = 25 steps, we default to 5 (see SimulationParams::volumeControlSteps).
    const double error = (volume - target) / target;
    mVolumeErrorIntegral += error * dt;
    const double kp = 2.3 / (mParams.volumeControlSteps * dt), ki = (kp / 8.7) * (kp / 8.7);
    return -(kp * error + ki * mVolumeErrorIntegral);
}

uint64_t Simulation::positionFingerprint() const
{
    const std::vector<Vec3f>& xs = mParticles.storedPositions();
    const auto mix = [](uint64_t z) { // splitmix64's finaliser
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    };
    return parallelSum<uint64_t>(0, xs.size(), [&](size_t p) {
        const uint64_t x = std::bit_cast<uint32_t>(xs[p][0]), y = std::bit_cast<uint32_t>(xs[p][1]),
                       z = std::bit_cast<uint32_t>(xs[p][2]);
        return mix(mix(mix(x ^ (p * 0x9e3779b97f4a7c15ull)) ^ y) ^ z);
    }) + xs.size();
}

double Simulation::maxParticleSpeed() const
{
    const std::vector<Vec3f>& v = mParticles.storedVelocities();
    return std::sqrt(parallelMax<double>(0, v.size(), 0.0, [&](size_t p) {
        const Vec3d vp = widen(v[p]);
        return dot(vp, vp);
    }));
}

double Simulation::rememberSpeed(double speed)
{
    const uint64_t memory = uint64_t(std::clamp(mParams.cflSpeedMemory, 1, kSpeedMemory));
    mRecentSpeeds[size_t(mStep % kSpeedMemory)] = speed;
    double remembered = speed;
    for (uint64_t back = 1; back < memory && back <= mStep; ++back)
        remembered = std::max(remembered, mRecentSpeeds[size_t((mStep - back) % kSpeedMemory)]);
    return remembered;
}

double Simulation::cflTimeStep(double particleSpeed) const
{
    // Boundary speeds over the longest step this can become (a key inside it counts) and over the
    // part of the boundary the grid sees (a FAB or solid may reach far outside the domain).
    const GridSpec& spec = mParams.grid;
    const Aabb visible = Aabb{spec.origin, spec.maxCorner()}.expanded(3.0 * spec.dx);
    const double t1 = mTime + 1.0 / (mParams.frameRate * mParams.minSubsteps);
    double speed = particleSpeed;
    for (const KinematicSolid& s : mSolids) {
        const RigidMotion& m = s.shape.motion;
        const Aabb box = s.shape.bounds(m.at(mTime)).united(s.shape.bounds(m.at(t1))).intersected(visible);
        speed = std::max(speed, m.maxPointSpeed(mTime, t1, box));
    }
    for (const fab::Fab& f : mFabs)
        speed = std::max({speed, f.maxMaterialSpeed(mTime, t1, visible), f.maxShapeSpeed(mTime, t1, visible)});
    // sqrt(|g| dx) bounds the speed gravity adds within a step [Bridson 2008, Sec. 3.1].
    speed += std::sqrt(length(mParams.gravity) * mParams.grid.dx);
    return speed > 0 ? mParams.cfl * mParams.grid.dx / speed : std::numeric_limits<double>::infinity();
}

FrameReport Simulation::advanceFrame(const std::function<void(const StepReport&, double)>& onSubstep)
{
    FrameReport frame;
    const double frameDt = 1.0 / mParams.frameRate;
    const double minDt = frameDt / mParams.maxSubsteps, maxDt = frameDt / mParams.minSubsteps;
    const StageTimes before = mTimes;
    // To the next frame boundary: a whole frame from a boundary (the frame loop's case, within
    // rounding of it), the rest of the frame from part-way into one (after `advance`, or a
    // frame stopped between substeps).
    const double frames = mTime * mParams.frameRate, nearest = std::round(frames);
    const double length = std::abs(frames - nearest) <= 1e-9 ? frameDt : (std::floor(frames) + 1.0) / mParams.frameRate - mTime;
    double done = 0.0;
    while (length - done > 1e-9 * frameDt) {
        const double remaining = length - done;
        const double speed = maxParticleSpeed();
        double dt = std::clamp(cflTimeStep(rememberSpeed(speed)), minDt, maxDt);
        if (frame.substeps + 1 >= mParams.maxSubsteps || dt >= remaining) dt = remaining;
        else if (dt > 0.5 * remaining) dt = 0.5 * remaining; // avoid a sliver step at frame end
        frame.maxCfl = std::max(frame.maxCfl, speed * dt / mParams.grid.dx);
        const StepReport step = advance(dt);
        done += dt;
        ++frame.substeps;
        frame.pressureIterations += step.pressure.iterations;
        frame.maxPressureIterations = std::max(frame.maxPressureIterations, step.pressure.iterations);
        frame.maxPressureResidual = std::max(frame.maxPressureResidual, step.pressure.residual);
        frame.pressureConverged = frame.pressureConverged && step.pressure.converged;
        frame.seeded += step.seeded;
        frame.deleted += step.deleted;
        frame.fabCounts.resize(step.fabs.perFab.size());
        for (size_t f = 0; f < step.fabs.perFab.size(); ++f) {
            frame.fabCounts[f].seeded += step.fabs.perFab[f].seeded;
            frame.fabCounts[f].deleted += step.fabs.perFab[f].deleted;
        }
        frame.temporaryParticles += step.fabs.temporary;
        if (onSubstep) onSubstep(step, (frameDt - length + done) / frameDt); // of the whole frame, not of what was left
    }
    frame.maxSpeed = maxParticleSpeed();
    for (size_t s = 0; s < frame.times.seconds.size(); ++s)
        frame.times.seconds[s] = mTimes.seconds[s] - before.seconds[s];
    return frame;
}

namespace {

/// out = in dilated by `reach` cells along `axis`: a window of 2 reach + 1 cells slides along
/// each line, its occupied cells counted, a whole x-row of lines at once for y and z (rows are
/// contiguous), so each cell is read twice and no index is divided.
void dilateAlong(const Array3<uint8_t>& in, int axis, int reach, Array3<uint8_t>& out)
{
    const Vec3i n = in.size();
    const size_t nx = size_t(n[0]);
    if (axis == 0) {
        parallelFor(0, size_t(n[1]) * size_t(n[2]), [&](size_t row) {
            const uint8_t* a = &in[row * nx];
            uint8_t* b = &out[row * nx];
            int count = 0;
            for (int i = 0; i < std::min(reach, n[0]); ++i) count += a[i];
            for (int i = 0; i < n[0]; ++i) {
                if (i + reach < n[0]) count += a[i + reach];
                b[i] = count > 0;
                if (i - reach >= 0) count -= a[i - reach];
            }
        }, 64);
        return;
    }
    // Along y (lines in one z-layer) or z (lines in one y-column of rows): `outer` picks the
    // other coordinate, `step` is the row stride along the axis.
    const int lines = n[axis], outer = axis == 1 ? n[2] : n[1];
    const size_t step = axis == 1 ? nx : nx * size_t(n[1]);
    const size_t outerStride = axis == 1 ? nx * size_t(n[1]) : nx;
    parallelFor(0, size_t(outer), [&](size_t o) {
        std::vector<uint16_t> count(nx, 0);
        const uint8_t* a = &in[o * outerStride];
        uint8_t* b = &out[o * outerStride];
        const auto add = [&](int line, int sign) {
            const uint8_t* r = a + size_t(line) * step;
            for (size_t i = 0; i < nx; ++i) count[i] = uint16_t(count[i] + sign * r[i]);
        };
        for (int l = 0; l < std::min(reach, lines); ++l) add(l, 1);
        for (int l = 0; l < lines; ++l) {
            if (l + reach < lines) add(l + reach, 1);
            uint8_t* r = b + size_t(l) * step;
            for (size_t i = 0; i < nx; ++i) r[i] = count[i] > 0;
            if (l - reach >= 0) add(l - reach, -1);
        }
    }, 1);
}

/// mask(c) = 1 where a particle lies within `reach` cells (a box) of cell c: occupancy from the
/// sorted cell ranges, dilated axis by axis.
void markCellsNear(const std::vector<uint32_t>& cellStart, const Vec3i& n, int reach, Array3<uint8_t>& mask,
                   Array3<uint8_t>& scratch)
{
    if (mask.size() != n) mask.resize(n, 0);
    if (scratch.size() != n) scratch.resize(n, 0);
    parallelFor(0, mask.count(), [&](size_t c) { mask[c] = cellStart[c + 1] > cellStart[c]; }, 8192);
    for (int axis = 0; axis < 3; ++axis) {
        dilateAlong(mask, axis, reach, scratch);
        std::swap(mask, scratch);
    }
}

} // namespace

void Simulation::buildSurface(StageTimes* times, std::vector<surface::SurfaceShift>* shifts)
{
    if (mFabs.empty()) {
        surface::buildLiquidSdf(mParticles, mCellStart, mGrid, mParams.surface, times, shifts);
        return;
    }
    // The particles plus FAB material just inside the FABs, so the seam is not read as a hole;
    // ghosts only where the kernel of a simulated particle reaches (not under the whole FAB).
    mSurfaceParticles.clear();
    mSurfaceParticles.append(mParticles);
    const fab::FabBands bands = ghostBands(times);
    {
        ScopedStageTimer timer(times, Stage::FabSurface);
        markCellsNear(mCellStart, mParams.grid.resolution, surface::kernelCells(mParams.surface) + 1,
                      mGhostCells, mGhostScratch);
        fab::appendSurfaceGhosts(mSurfaceParticles, mFabs, mTime, mParams.grid, mParams.seeding.particlesPerCell,
                                 ghostDepth(), mGhostCells, bands);
    }
    {
        ScopedStageTimer timer(times, Stage::Sort);
        mSurfaceParticles.sortByCell(mParams.grid, mSurfaceCellStart);
    }
    surface::buildLiquidSdf(mSurfaceParticles, mSurfaceCellStart, mGrid, mParams.surface, times, shifts);
}

void Simulation::updateSurface(StageTimes* times)
{
    mNearWaterValid = false;
    {
        ScopedStageTimer timer(times, Stage::Sort);
        mParticles.sortByCell(mParams.grid, mCellStart);
    }
    if (mStep == 0) {
        // The grid holds no velocity before the first step: give frame 0's outputs the initial
        // liquid's (the first step transfers afresh, so the simulation is unchanged).
        transfer::particlesToGrid(mParticles, mCellStart, mGrid, mParams.transfer, nullptr);
        extrapolation::extrapolateVelocity(mGrid, int(std::ceil(mParams.cfl)) + 2, nullptr);
    }
    buildSurface(times, &mSurfaceShifts);
    mParticlePhi = mGrid.liquidPhi();
    // The simulated volume excludes cells whose centre is inside a FAB (the ghosts fill them).
    const fab::FabBands bands = ghostBands(times);
    Array3<double>& phi = mGrid.liquidPhi();
    if (!bands.empty()) {
        ScopedStageTimer timer(times, Stage::FabSurface);
        const double half = 0.5 * mParams.grid.dx;
        // It raises phi only where phi < dx / 2, next to a particle, where the bands are exact.
        const Vec3i n = phi.size();
        parallelForLayers(0, n[2], [&](int k) {
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) {
                    double& p = phi(i, j, k);
                    if (p >= half) continue; // max(p, half) is p
                    for (const fab::FabBand* band : bands)
                        if ((*band)(i, j, k) < 0.0) {
                            p = std::max(p, half); // once: the others' would not change it
                            break;
                        }
                }
        });
    }
    {
        ScopedStageTimer timer(times, Stage::Surface);
        mSimulatedVolume = surface::liquidVolume(mGrid);
        mSurfaceSource = {true, mTime, positionFingerprint()};
    }
    if (!bands.empty()) {
        ScopedStageTimer timer(times, Stage::FabSurface);
        fab::uniteWithFabs(bands, mGrid);
    }
}

} // namespace fabsim
