/// @brief Fluxed animated boundaries [SS17]: an animated shape plus a material velocity.
///
/// The simulated region is the material that lies in no FAB [SS17 Sec. 4]. The paper's two
/// touch points [SS17 Sec. 4.1, Fig. 5]:
///  1. boundary value solve: cells inside a FAB are Neumann boundaries of the projection whose
///     face velocity is the *material* velocity (`FabBoundary`, used by boundary::rasterize);
///  2. material set update: particles that end in a FAB are deleted, and temporary particles
///     seeded in a thin band inside each FAB, advected with the material velocity over dt, become
///     simulation particles if they end outside every FAB [SS17 Fig. 7] (`updateMaterialSet`).
/// fabsim's FABs also reach the liquid surface (`uniteWithFabs`, `appendSurfaceGhosts`), damping
/// (`applyDamping`), the CFL bound (`maxMaterialSpeed`, `maxShapeSpeed`) and the written surface;
/// docs/architecture.md lists every place with the instant (t or t + dt) it uses.
/// Whether a FAB acts as a source, a sink or a kinematic solid follows from the material
/// velocity minus the shape velocity alone [SS17 Sec. 4.2, Fig. 6].
///
/// Overlapping FABs: a point inside several FABs belongs to the *first* of them in scene order,
/// and only that FAB's material is there. Seeding (a candidate is seeded by the FAB that owns
/// it), deletion and its per-FAB stats, the surface ghosts, the closed cells and face velocities
/// of the boundary solve, and damping all apply this one rule (`containingFab`). Kinematic solids
/// come before every FAB in the boundary solve.
/// Units: metres, seconds. Thread-safe after construction.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Motion.h"
#include "fabsim/core/Particles.h"
#include "fabsim/fab/FabBand.h"
#include "fabsim/fab/FabShape.h"
#include "fabsim/fab/MaterialVelocity.h"

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace fabsim::fab {

enum class DampingProfile { Linear, Quadratic, Smooth };

/// Velocity damping toward the material velocity outside the FAB, within `width` of it [SS17 Sec. 3].
struct Damping {
    double width = 0.0;    ///< m; 0 disables
    double strength = 0.0; ///< 1/s at the FAB surface
    DampingProfile profile = DampingProfile::Quadratic;
};

struct Fab {
    std::string name;
    FabShapePtr shape;            ///< where the FAB is; its velocity is the shape velocity
    MaterialVelocityPtr material; ///< null: use the shape velocity (the naive kinematic wall)
    Damping damping;
    double bandMargin = 1.0;      ///< seeding band beyond the CFL reach, in cells

    Vec3d materialVelocity(const Vec3d& x, double t) const;
    Mat3d materialGradient(const Vec3d& x, double t, double h) const;
    /// Material velocities (and gradients, if `gradients` is not empty) at a span of points:
    /// MaterialVelocity::sample, or the shape velocity for the naive wall.
    void sampleMaterial(std::span<const Vec3d> xs, double t, std::span<Vec3d> velocities, std::span<Mat3d> gradients,
                        double h) const;
    /// Displacement since t = 0 of the material at x (MaterialVelocity::displacement).
    Vec3d materialDisplacement(const Vec3d& x, double t) const;
    /// Bounds of |material velocity| and of |shape velocity| over the FAB's part of `region`
    /// (finite: the domain, not the FAB's whole extent) during [t0, t1], keys inside included.
    double maxMaterialSpeed(double t0, double t1, const Aabb& region) const;
    double maxShapeSpeed(double t0, double t1, const Aabb& region) const;
    /// Bound of |material - shape velocity| over the same: the shape's own bound when it has one
    /// (FabShape::maxSpeedRelativeTo), 0 for the naive wall (the material is the shape), else the
    /// sum of the two speed bounds.
    double maxRelativeSpeed(double t0, double t1, const Aabb& region) const;
    /// Neither the shape nor the material velocity changes with time: the boundary solve's
    /// rasterisation and the FAB's bands are computed once.
    bool isStatic() const;
};

/// How far the seeding reaches into a FAB over [t, t + dt]: `relative`, the farthest the material
/// moves relative to the FAB surface (Fab::maxRelativeSpeed over the whole step, a key inside it
/// included, on the part of the FAB in view), and `band`, the seeding band's depth (relative + the FAB's
/// margin in cells) [SS17 Fig. 7]. `fromLabels`: the shape seeds every cell from its material's
/// own lattice (FabShape::seedsFromLabels, with a stratified particle count), so the seeding reads
/// the FAB's band outside it only within a cell's reach (1.5 x 0.87 dx; a cell farther out holds
/// no point inside and the shape's air never enters), not as deep as the band.
struct SeedingReach {
    double relative = 0.0, band = 0.0;
    bool fromLabels = false;
};
SeedingReach seedingReach(const Fab& fab, const GridSpec& spec, int particlesPerCell, double t, double dt);

/// A FAB as the boundary of the step from t0 to t1: its shape at t1 and, on its faces, the mean of
/// its material velocity at t0 and t1 (without material, the shape's velocity at t1). The grid
/// velocity the projection makes is the one the liquid moves with from t0 to t1, so the flux a
/// face carries over the step is the time integral of m . n, which the trapezoid rule takes to
/// second order in dt (m at t1 alone is first order: in a standing swell window it put the
/// window's wave a fraction of omega dt ahead; bench/RESULTS.md, issue #8). The two instants are
/// those the FAB's bands and an ocean's inverse lattices already hold.
class FabBoundary final : public BoundaryField {
public:
    FabBoundary(const Fab& fab, double t0, double t1) : mFab(fab), mShape(fab.shape->at(t1)), mT0(t0), mT1(t1) {}
    double signedDistance(const Vec3d& x) const override { return mShape->signedDistance(x); }
    double sideOf(const Vec3d& x) const override { return mShape->sideOf(x); }
    double distanceBound(const Vec3d& x) const override { return mShape->distanceBound(x); }
    Vec3d velocity(const Vec3d& x) const override
    {
        if (!mFab.material) return mShape->velocity(x);
        const Vec3d v1 = mFab.material->velocity(x, mT1);
        return mT0 == mT1 ? v1 : (mFab.material->velocity(x, mT0) + v1) * 0.5;
    }
    void velocities(std::span<const Vec3d> xs, std::span<Vec3d> out) const override;
    bool velocitiesAt(bool early, std::span<const Vec3d> xs, std::span<Vec3d> out) const override
    {
        if (!mFab.material || mT0 == mT1) return false;
        mFab.material->sample(xs, early ? mT0 : mT1, out, {}, 0.0);
        return true;
    }
    bool uniformVelocity(Vec3d& v) const override { return mFab.material && mFab.material->isUniform(v); } // (v + v) / 2 = v
    double earlyTime() const override { return mT0; }
    double lateTime() const override { return mT1; }
    Aabb bounds() const override { return mShape->bounds(); }
    double maxSpeed(const Aabb& region) const override
    {
        const double shape = mShape->maxSpeed(region);
        const Aabb box = bounds().intersected(region);
        return mFab.material && !box.isEmpty()
                   ? std::max({shape, mFab.material->maxSpeed(box, mT0), mFab.material->maxSpeed(box, mT1)})
                   : shape;
    }
    bool closesCells() const override { return true; }

private:
    const Fab& mFab;
    BoundaryPtr mShape;
    double mT0, mT1;
};

/// Every FAB as the boundary of the step from t0 to t1 (`FabBoundary`), in FAB order.
BoundaryList fabBoundaries(const std::vector<Fab>& fabs, double t0, double t1);
/// Every FAB's shape frozen at t (shape velocity), in FAB order.
std::vector<BoundaryPtr> fabShapesAt(const std::vector<Fab>& fabs, double t);

/// The FAB that owns x (the first in order whose shape contains it), or -1.
int containingFab(const std::vector<BoundaryPtr>& shapes, const Vec3d& x);

/// Every FAB's band at one instant, in FAB order (FabBand.h); the functions below read distances
/// from them instead of querying the shapes.
using FabBands = std::vector<const FabBand*>;

/// Liquid phi <- min(liquid phi, FAB phi) at cell centres: the material inside FABs is liquid,
/// so the free surface runs on across the seam. `centres`: the FABs' cell-centre bands at the
/// liquid's time. Beyond a band the FAB phi is its bound (the sign exact): deep inside a FAB the
/// united phi is a negative bound rather than the distance, which only sign tests read. Far from
/// the water a band's coarse tiles give interpolated values (FabBand::exactAt).
void uniteWithFabs(const FabBands& centres, MacGrid& grid);

/// Append positions of FAB material just inside each FAB (strata points, no jitter, within
/// `depth` of the FAB surface) for the particle surface reconstruction: with them the kernel
/// average sees liquid on the FAB side of the seam, as it is, instead of a hole. Only cells
/// where `wanted` is non-zero (those the surface kernel of a simulated particle reaches) get
/// ghosts; elsewhere the FAB's own distance is the surface (`uniteWithFabs`). Only the cells of
/// each FAB's band are visited: `centres` (at t) must be exact within depth + 0.87 dx where a
/// tile is exact; in a coarse tile the shape is asked at the cell's centre.
void appendSurfaceGhosts(Particles& particles, const std::vector<Fab>& fabs, double t, const GridSpec& spec,
                         int particlesPerCell, double depth, const Array3<uint8_t>& wanted, const FabBands& centres);

/// Per-FAB bookkeeping of one material set update.
struct FabCounts {
    size_t seeded = 0, deleted = 0;
};

struct MaterialSetReport {
    std::vector<FabCounts> perFab;
    size_t killed = 0;    ///< particles outside the kill box
    size_t temporary = 0; ///< temporary particles advected this step (the seeding cost)
    size_t seeded() const;
    size_t deleted() const;
};

struct SeedingSettings {
    int particlesPerCell = 8;
    /// Sub-steps of the trajectories of candidates that start outside every FAB, in the air:
    /// material that enters a FAB and leaves it again within one step (past a convex corner or
    /// edge, or the silhouette of a curved FAB) is emitted if a sub-step finds it inside. With 1
    /// it never is, and the emitted volume misses O(|m - s| dt / L) of the flux (a cube turned
    /// about a general axis: -2.8% at 0.67 cells per step); with 4, -0.8% (bench/RESULTS.md).
    int fluxSubsteps = 4;
    bool withAffine = false; ///< give new particles C = material velocity gradient (particles that carry C)
    /// The step's liquid phi at cell centres (simulated liquid united with the FABs): candidates
    /// that start outside every FAB are followed only where it is air (elsewhere the simulated
    /// particles are the material). Null: none are.
    const Array3<double>* liquidPhi = nullptr;
};

/// FAB touch point 2 [SS17 Sec. 4.1, Fig. 7], from time t to t + dt (particles already advected).
/// Particles inside `solids` at t + dt are never seeded. `before` and `after`: the FABs'
/// cell-centre bands at t and t + dt, exact within the seeding band + 0.87 dx (seedingReach) and
/// within dx; seeding visits the cells of `before`'s band only.
MaterialSetReport updateMaterialSet(Particles& particles, const std::vector<Fab>& fabs, const std::optional<Aabb>& killBox,
                                    const GridSpec& spec, const BoundaryList& solids, const SeedingSettings& seeding,
                                    const FabBands& before, const FabBands& after, double t, double dt);

/// What `applyDamping` keeps between calls, so that a step allocates nothing.
struct DampingScratch {
    Array3<uint8_t> needed;               ///< grid nodes at a corner of a particle's cell
    std::vector<Array3<double>> distance; ///< per damped FAB, its distance at the needed nodes
};

/// Blend particle velocities (and APIC's C, toward the material velocity gradient) toward the
/// material near FABs (after grid-to-particle): v += (m - v)(1 - exp(-strength profile dt)), the
/// closed form of dv/dt = -strength profile (v - m) over the step. A particle in the damping
/// zones of several FABs is damped by the first of them in order. The profile's distance is
/// interpolated trilinearly from the FAB's distances at the corners of the particle's cell
/// (asked once per node of the cells that hold particles, not once per particle). That is exact
/// for a planar surface and errs by about dx^2 / (8 r) where the distance curves with radius r
/// (0.19 dx at 0.64 cells from a turned cube's edge, tested); a particle outside the grid asks
/// the shape. With `bands` (each FAB's band on the cell centres at t), a cell whose band value
/// puts all its corners beyond the zone's width or inside the FAB (the band's Lipschitz bound,
/// FabBand.h) asks nothing and damps nothing: the same result, with the distances asked only
/// near the FAB's surface.
void applyDamping(Particles& particles, const std::vector<Fab>& fabs, const GridSpec& spec, double t, double dt,
                  DampingScratch& scratch, const FabBands* bands = nullptr);
inline void applyDamping(Particles& particles, const std::vector<Fab>& fabs, const GridSpec& spec, double t, double dt)
{
    DampingScratch scratch;
    applyDamping(particles, fabs, spec, t, dt, scratch);
}

} // namespace fabsim::fab
