/// @brief The liquid time step: FLIP/PIC/APIC on a MAC grid, shaped like [SS17 Fig. 5].
///
/// `advance(dt)` lists the stages in physical order. The FAB method's two touch points are the
/// boundary value solve and the material set update [SS17 Sec. 4.1]; FABs also reach the liquid
/// surface (union, ghosts), damping and the CFL bound: docs/architecture.md lists each place and
/// the instant it uses. `advanceFrame` is the CFL sub-stepping loop around `advance`.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Motion.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Timing.h"
#include "fabsim/fab/Fab.h"
#include "fabsim/solver/Boundary.h"
#include "fabsim/solver/DensityCorrection.h"
#include "fabsim/solver/Projection.h"
#include "fabsim/solver/Reseeding.h"
#include "fabsim/solver/LiquidSurface.h"
#include "fabsim/solver/Seeding.h"
#include "fabsim/solver/Separation.h"
#include "fabsim/solver/SurfaceDetail.h"
#include "fabsim/solver/Transfer.h"

#include <array>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace fabsim {

/// The most substeps the CFL's speed memory holds (SimulationParams::cflSpeedMemory).
constexpr int kSpeedMemory = 32;

/// Everything that shapes the time step; plain data with documented defaults.
struct SimulationParams {
    GridSpec grid;
    Vec3d gravity{0.0, 0.0, -9.81};  ///< m/s^2, z up
    transfer::Params transfer;
    projection::Params pressure;
    surface::Params surface;
    seeding::Params seeding;
    reseeding::Params reseeding;
    separation::Params separation;
    /// Density projection on particle positions [Kugelstadt et al. 2021], after the pressure solve.
    density::Params density;
    /// Volume control [Kim et al. 2007, "Simulation of bubbles in foam with the volume control
    /// method", Sec. 3]: a uniform divergence in the liquid steers the particle-surface volume
    /// back to (volume per particle at t = 0) x (particle count).
    bool volumeControl = true;
    /// Steps to remove ~90% of a volume error. [Kim et al. 2007] use 25; on the 32^3 dam break
    /// 25 lets the splash swing the volume by 2.6%, 5 by 0.7% (48^3: 1.9% vs 0.5%) with the
    /// standing-wave frequency and the APIC angular momentum unchanged (bench/RESULTS.md).
    double volumeControlSteps = 5.0;
    /// Sub-steps for FAB seeding candidates that start in the air (fab::SeedingSettings::fluxSubsteps).
    int fabFluxSubsteps = 4;
    /// FAB bands exact at every tile, not only near the simulated water (fab::NearWater; far
    /// from it a moving FAB's band tiles are interpolated from their corners).
    bool fabExactFarField = false;
    /// A moving scene's boundaries rasterised on every face each step, instead of near the
    /// particles only (Simulation::boundaryReach; the same results: for tests).
    bool boundaryFarField = false;
    double cfl = 1.0;                ///< max cells a particle may cross per substep
    /// `advanceFrame`'s substeps whose largest particle speed the CFL reads (1: the speed now; at
    /// most kSpeedMemory; substeps taken by `advance` alone are not recorded). A step that
    /// lengthens and shortens with a wave's phase drains the wave: switching between 1 and 2
    /// substeps per frame as its speed crossed the CFL's threshold, a standing wave (32 cells per
    /// wavelength, a = 1 cell) kept 0.68 of its amplitude over 5 periods, even with pure FLIP;
    /// with 12, 0.93. The drain per switch follows the step's change, a frame / N^2 at N
    /// substeps per frame, and a memory counted in substeps is long where N is small (half a
    /// second at one substep per frame) and short where the steps are many: the dam break took
    /// 3% more substeps (a memory of 0.25 s: 18%; bench/RESULTS.md, issue #8).
    int cflSpeedMemory = 12;
    int minSubsteps = 1;             ///< per frame
    int maxSubsteps = 16;            ///< per frame; the CFL is exceeded rather than taking more
    int extrapolationLayers = 0;     ///< 0 = ceil(cfl) + 2
    double frameRate = 24.0;         ///< frames per second
};

/// A kinematic solid: a keyframed rigid shape; the liquid sees its shape velocity.
struct KinematicSolid {
    std::string name;
    MovingShape shape;
};

struct StepReport {
    double dt = 0;
    pressure::SolveReport pressure;
    density::Report density;
    size_t seeded = 0, deleted = 0; ///< all causes (FABs, kill box, reseeding)
    fab::MaterialSetReport fabs;
};

struct FrameReport {
    int substeps = 0;
    int pressureIterations = 0;    ///< summed over substeps
    int maxPressureIterations = 0; ///< largest single solve
    double maxPressureResidual = 0;
    bool pressureConverged = true;
    double maxSpeed = 0;           ///< m/s, particles at the end of the frame
    double maxCfl = 0;             ///< largest cells-per-substep actually taken
    size_t seeded = 0, deleted = 0;
    std::vector<fab::FabCounts> fabCounts; ///< per FAB, summed over substeps
    size_t temporaryParticles = 0;         ///< FAB seeding candidates advected, summed over substeps
    StageTimes times;
};

/// What a step reads besides the particles and the scene: with them, enough to continue a run
/// exactly (bit-identical at one thread; scene/Checkpoint.h stores it). Everything else a step
/// uses is rebuilt each step from these (the grid, the cell sort, the Poisson system), or is a
/// cache of pure functions of time (FAB shape and velocity frames, substep shapes).
struct SimulationState {
    double time = 0.0;                ///< s
    uint64_t step = 0;                ///< substeps taken; keys the reseeding random numbers
    double volumePerParticle = 0.0;   ///< volume control's target per particle (m^3; 0: not yet set)
    double volumeErrorIntegral = 0.0; ///< volume control's integral term (s)
    /// The CFL's speed memory (SimulationParams::cflSpeedMemory): the largest particle speed
    /// (m/s) at the start of substep n, in slot n % kSpeedMemory.
    std::array<double, kSpeedMemory> recentSpeeds{};
};

class Simulation {
public:
    Simulation(SimulationParams params, std::vector<KinematicSolid> solids, std::vector<fab::Fab> fabs = {},
               std::optional<Aabb> killBox = std::nullopt);

    const SimulationParams& params() const { return mParams; }
    Particles& particles() { return mParticles; }
    const Particles& particles() const { return mParticles; }
    const MacGrid& grid() const { return mGrid; }
    MacGrid& grid() { return mGrid; }
    const std::vector<KinematicSolid>& solids() const { return mSolids; }
    const std::vector<fab::Fab>& fabs() const { return mFabs; }
    double time() const { return mTime; }
    void setTime(double t) { mTime = t; }

    SimulationState state() const
    {
        return {mTime, mStep, mVolumePerParticle, mVolumeErrorIntegral, mRecentSpeeds};
    }
    /// Continue from a stored state and its particles (in their stored order). The boundary is
    /// rasterised afresh at the next step.
    /// @note `updateSurface` is needed before any output, as after `advanceFrame`.
    void restore(const SimulationState& state, Particles particles);

    /// Seed liquid inside `shape` (outside the solids at the current time).
    size_t addLiquid(const Shape& shape, const Vec3d& velocity);
    /// The same with the velocity of a field at the current time (and, where the particles carry C, its gradient as C).
    size_t addLiquid(const Shape& shape, const fab::MaterialVelocity& velocity);

    /// World boxes where the moving FABs' bands stay exact though no simulated water is near
    /// (fab::NearWater): where an output reads the liquid surface, a probe's column.
    void keepFabBandsExactIn(std::vector<Aabb> boxes)
    {
        mExactBoxes = std::move(boxes);
        mNearWaterValid = false;
    }

    /// The FAB bands' coarse tiles now, over every FAB and band (fab::FabBand::coarseTiles).
    size_t coarseBandTiles() const;

    /// One substep of length dt (s).
    StepReport advance(double dt);
    /// Substep until the next frame boundary; `onSubstep(report, fractionOfFrameDone)` after each.
    FrameReport advanceFrame(const std::function<void(const StepReport&, double)>& onSubstep = {});

    /// Seconds per stage since construction (every `advance`).
    const StageTimes& stageTimes() const { return mTimes; }
    /// Largest particle speed (m/s).
    double maxParticleSpeed() const;
    /// Rebuild the liquid signed distance from the particles, united with the FAB material (for
    /// outputs between steps), and measure the simulated volume (particles only). Before the
    /// first step it also transfers the particle velocities to the grid (and extrapolates them),
    /// so that frame 0's grid velocity outputs are those of the initial liquid, not zero. The
    /// next step starts from this surface instead of building it again when the time and the
    /// particle positions are still the same (a fingerprint of every position, in order: any
    /// change in between, through `particles()` or a Python view, rebuilds it).
    /// `times`: where its stages are counted (the next step reuses its surface instead of
    /// building one, so the work is the step's); null leaves it untimed.
    void updateSurface(StageTimes* times = nullptr);
    /// |curl u| (1/s) of the grid velocity at each particle (central differences over one cell
    /// of the trilinear face-velocity interpolant), into `out` (resized). Threading: parallel.
    void particleVorticity(std::vector<float>& out) const;
    /// Volume (m^3) of the particle-built liquid outside FABs, from the last `updateSurface`.
    double simulatedVolume() const { return mSimulatedVolume; }
    /// The solids evaluated at time t, in the form the stages consume.
    BoundaryList solidsAt(double t) const;

    /// The liquid surface for outputs at voxel dx / `refinement`, sampled in its narrow band:
    /// the solver's own particle surface (the distance the projection and `liquid_volume` use,
    /// so the written surface sits where the simulated water is), closed at the domain walls.
    /// Call `updateSurface` first. Voxel (i, j, k) is centred at `origin + voxelSize (i, j, k)`.
    struct SurfaceBand {
        double voxelSize = 0.0;
        Vec3d origin;
        std::vector<Vec3i> voxels;
        std::vector<float> united;    ///< simulated liquid and FAB material together [SS17 Sec. 7.2]
        std::vector<float> simulated; ///< the simulated liquid alone, cut at the FABs (with FABs only)
        std::vector<float> fab;       ///< the FAB material alone (with FABs only)
        std::vector<Vec3f> velocity;  ///< grid velocity at each voxel (m/s), for motion blur
    };
    /// With `detail`, the band reaches as far as its offsets and carries the detail (SurfaceDetail).
    SurfaceBand outputSurface(int refinement, const SurfaceDetail* detail = nullptr) const;

private:
    /// The CFL step for particles moving at `particleSpeed` (and the boundaries' own speeds).
    double cflTimeStep(double particleSpeed) const;
    /// `speed` (the particles' now) remembered: the largest of the last cflSpeedMemory substeps.
    double rememberSpeed(double speed);
    /// Order-dependent fingerprint of every particle position (bit patterns, mixed, summed).
    uint64_t positionFingerprint() const;
    double volumeControlDivergence(double dt);
    /// Liquid phi from the particles (and, with FABs, FAB material just inside the seam).
    void buildSurface(StageTimes* times, std::vector<surface::SurfaceShift>* shifts = nullptr);
    /// Each FAB's band of `slot` at time t on `lattice`, exact within `width` (fab/FabBand.h):
    /// kept when it already covers that (the last step's end, or a FAB whose shape never moves),
    /// built otherwise. Returns the bands in FAB order.
    enum class BandSlot { Start, End, EndNodes };
    fab::FabBands refreshBands(BandSlot slot, double t, const std::vector<fab::FabBand::Width>& width, StageTimes* times);
    /// The cell-centre band the surface needs: the ghosts' depth (and the closed faces') inside,
    /// the liquid union's reach outside (the particles' phi is at most R there), each + 0.87 dx
    /// for the points of a cell.
    fab::FabBand::Width surfaceWidth() const;
    /// How deep the surface ghosts reach into a FAB, and the FABs' bands at the current time
    /// that cover it.
    double ghostDepth() const { return (mParams.surface.kernelRadius + 1.0) * mParams.grid.dx; }
    /// Cells past a particle's cell within which a step reads boundary faces: the liquid's cells
    /// (the particle surface's kernel) with the pressure increment's two extrapolated layers past
    /// them, and the faces a particle's path and stencil reach (ceil(cfl) + 2, or the
    /// extrapolation's layers if more); the density correction's largest move (a cell at most by
    /// default) and one cell for the kernel's reach past a cell. A moving scene rasterises its
    /// boundaries on the faces of the particles' box grown by this (MacGrid::boundaryRegion).
    int boundaryReach() const
    {
        const int path = std::max(int(std::ceil(mParams.cfl)) + 2, extrapolationLayers());
        const int moves = std::max(1, int(std::ceil(mParams.density.maxDisplacement)));
        return std::max(surface::kernelCells(mParams.surface) + 2, path) + moves + 1;
    }
    /// The velocity extrapolation's rings after the projection (SimulationParams::extrapolationLayers).
    int extrapolationLayers() const
    {
        return mParams.extrapolationLayers > 0 ? mParams.extrapolationLayers : int(std::ceil(mParams.cfl)) + 2;
    }
    fab::FabBands ghostBands(StageTimes* times);
    /// Where the moving FABs' bands must be exact at the current step: the blocks within the
    /// particle surface's kernel, the extrapolation's layers and two cells of a simulated
    /// particle (null with fabExactFarField). Found afresh at each step's start and each
    /// updateSurface, once for all the bands built there.
    const fab::NearWater* nearWater();
    std::vector<Aabb> mExactBoxes; ///< keepFabBandsExactIn's

    SimulationParams mParams;
    std::vector<KinematicSolid> mSolids;
    std::vector<fab::Fab> mFabs;
    fab::DampingScratch mDamping; ///< kept across steps
    std::optional<Aabb> mKillBox;
    double mSimulatedVolume = 0.0;
    Particles mParticles;
    MacGrid mGrid;
    pressure::PcgSolver mPressureSolver;
    projection::PoissonSystem mPoisson;
    std::vector<uint32_t> mCellStart;
    Particles mSurfaceParticles; ///< particles + FAB ghosts for the surface (only with FABs)
    std::vector<uint32_t> mSurfaceCellStart;
    Array3<uint8_t> mGhostCells; ///< cells that get FAB ghosts (near simulated particles)
    Array3<uint8_t> mGhostScratch; ///< markCellsNear's, kept across steps
    Array3<double> mParticlePhi; ///< particle (and ghost) distance of the last updateSurface, before the FAB union
    std::vector<surface::SurfaceShift> mSurfaceShifts; ///< its curvature correction's moves (the output surface's too)
    /// Per FAB: its distance at the cell centres at the step's start and end, at the nodes at its end.
    struct Bands {
        fab::FabBand start, end, endNodes;
    };
    std::vector<Bands> mBands;
    fab::NearWater mNearWater;
    bool mNearWaterValid = false; ///< mNearWater holds the particles as they are
    std::vector<boundary::FaceVelocityMemory> mFaceMemory; ///< per FAB: its closed and cut faces' velocities at the last step's end
    double mTime = 0.0;
    double mVolumePerParticle = 0.0; ///< target liquid volume / particle count, set at the first step
    double mVolumeErrorIntegral = 0.0;
    std::array<double, kSpeedMemory> mRecentSpeeds{}; ///< SimulationState::recentSpeeds
    uint64_t mStep = 0;
    bool mBoundaryRasterised = false;
    /// What mParticlePhi was built from: the time and a fingerprint of the sorted positions.
    struct SurfaceSource {
        bool valid = false;
        double time = 0.0;
        uint64_t positions = 0;
    } mSurfaceSource;
    StageTimes mTimes;
};

} // namespace fabsim
