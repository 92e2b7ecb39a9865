/// @brief Fluxed animated boundaries [SS17]: an animated shape plus a material velocity.
///
/// The simulated region is the material that lies in no FAB [SS17 Sec. 4]. A FAB touches the
/// time step in exactly two places [SS17 Sec. 4.1, Fig. 5]:
///  1. boundary value solve: cells inside a FAB are Neumann boundaries of the projection whose
///     face velocity is the *material* velocity (`FabBoundary`, used by boundary::rasterize);
///  2. material set update: particles that end in a FAB are deleted, and temporary particles
///     seeded in a thin band inside each FAB, advected with the material velocity over dt, become
///     simulation particles if they end outside every FAB [SS17 Fig. 7] (`updateMaterialSet`).
/// Whether a FAB acts as a source, a sink or a kinematic solid follows from the material
/// velocity minus the shape velocity alone [SS17 Sec. 4.2, Fig. 6].
/// Units: metres, seconds. Thread-safe after construction.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Motion.h"
#include "fabsim/core/Particles.h"
#include "fabsim/fab/FabShape.h"
#include "fabsim/fab/MaterialVelocity.h"

#include <optional>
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
    /// Displacement since t = 0 of the material at x (MaterialVelocity::displacement).
    Vec3d materialDisplacement(const Vec3d& x, double t) const;
    /// Bound of |material velocity| and of |shape velocity| over the FAB at time t.
    double maxMaterialSpeed(double t) const;
    double maxShapeSpeed(double t) const;
};

/// A FAB frozen at time t for the boundary value solve: its shape, and its *material* velocity.
class FabBoundary final : public BoundaryField {
public:
    FabBoundary(const Fab& fab, double t) : mFab(fab), mShape(fab.shape->at(t)), mTime(t) {}
    double signedDistance(const Vec3d& x) const override { return mShape->signedDistance(x); }
    Vec3d velocity(const Vec3d& x) const override
    {
        return mFab.material ? mFab.material->velocity(x, mTime) : mShape->velocity(x);
    }
    Aabb bounds() const override { return mShape->bounds(); }
    double maxSpeed() const override
    {
        const double shape = mShape->maxSpeed();
        return mFab.material ? std::max(shape, mFab.material->maxSpeed(bounds(), mTime)) : shape;
    }
    bool closesCells() const override { return true; }

private:
    const Fab& mFab;
    BoundaryPtr mShape;
    double mTime;
};

BoundaryList fabBoundaries(const std::vector<Fab>& fabs, double t);
/// Every FAB's shape frozen at t (shape velocity), in FAB order.
std::vector<BoundaryPtr> fabShapesAt(const std::vector<Fab>& fabs, double t);

/// Liquid phi <- min(liquid phi, FAB phi) at cell centres: the material inside FABs is liquid,
/// so the free surface runs on across the seam.
void uniteWithFabs(const std::vector<Fab>& fabs, double t, MacGrid& grid);

/// Append positions of FAB material just inside each FAB (strata points, no jitter, within
/// `depth` of the FAB surface) for the particle surface reconstruction: with them the kernel
/// average sees liquid on the FAB side of the seam, as it is, instead of a hole. Only cells
/// where `wanted` is non-zero (those the surface kernel of a simulated particle reaches) get
/// ghosts; elsewhere the FAB's own distance is the surface (`uniteWithFabs`).
void appendSurfaceGhosts(Particles& particles, const std::vector<Fab>& fabs, double t, const GridSpec& spec,
                         int particlesPerCell, double depth, const Array3<uint8_t>& wanted);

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
    uint64_t seed = 1;
    double jitter = 1.0;
    bool withAffine = false; ///< give new particles C = material velocity gradient (APIC)
    /// Near the free surface (air within 2 cells, the surface kernel's reach) new particles sit
    /// on an unjittered lattice carried along by the material displacement, elsewhere they are
    /// jittered. The ghost-fluid pressure turns the bumps of a jittered particle surface into flow
    /// (moving window: 5.9% of the window speed with jitter, 6.0% with jitter only along the
    /// flow, 0.2% on the lattice); a lattice that does not move with the material aliases with
    /// the flux (up to 19% off in Fig. 6). `liquidPhi` (cell-centred, the step's liquid surface)
    /// says where the air is; null: jitter everywhere.
    const Array3<double>* liquidPhi = nullptr;
};

/// FAB touch point 2 [SS17 Sec. 4.1, Fig. 7], from time t to t + dt (particles already advected).
/// Particles inside `solids` at t + dt are never seeded.
MaterialSetReport updateMaterialSet(Particles& particles, const std::vector<Fab>& fabs, const std::optional<Aabb>& killBox,
                                    const GridSpec& spec, const BoundaryList& solids, const SeedingSettings& seeding,
                                    double t, double dt, uint64_t step);

/// Blend particle velocities toward the material velocity near FABs (after grid-to-particle).
void applyDamping(Particles& particles, const std::vector<Fab>& fabs, double t, double dt);

} // namespace fabsim::fab
