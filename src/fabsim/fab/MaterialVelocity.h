/// @brief Material velocity fields of FABs: what the prescribed material does [SS17 Sec. 4, 4.4].
///
/// A FAB couples to the solver only through v(x, t) (boundary value solve) and its gradient
/// (the affine matrix C given to particles seeded by the material set update). Ocean fields
/// (Stokes waves, spectra: a Lagrangian map X(x0, t) and its time derivative, inverted to
/// Eulerian samples) implement this same interface; the solver does not change for them.
/// Units: m/s, 1/s. Implementations are immutable and thread-safe.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"

#include <memory>
#include <span>

namespace fabsim::fab {

class MaterialVelocity {
public:
    virtual ~MaterialVelocity() = default;
    virtual Vec3d velocity(const Vec3d& xyz, double t) const = 0;
    /// Velocity gradient G_ij = d v_i / d x_j; central differences with step h unless overridden.
    virtual Mat3d gradient(const Vec3d& xyz, double t, double h) const;
    /// How far the material now at x has moved since t = 0 (X(x0, t) - x0 for the Lagrangian
    /// map X); v(x, t) t unless overridden, exact for a constant field. The material set update
    /// seeds along free surfaces on a particle lattice translated by this displacement (per
    /// cell), so that each lattice point of material is emitted once, without jitter [SS17
    /// Fig. 7]. Fields with a Lagrangian map (waves) should return it here; for rotations the
    /// per-cell translation is an approximation.
    virtual Vec3d displacement(const Vec3d& xyz, double t) const { return velocity(xyz, t) * t; }
    /// Upper bound of |v| over `region` at time t (for the CFL condition and the seeding band).
    virtual double maxSpeed(const Aabb& region, double t) const = 0;
    /// Upper bound of dot(v, direction) over `region` at time t, `direction` of unit length;
    /// maxSpeed unless overridden.
    virtual double maxAlong(const Aabb& region, double t, const Vec3d&) const { return maxSpeed(region, t); }
    /// True when v does not depend on t (a FAB with a static shape is then rasterised once).
    virtual bool isSteady() const { return false; }
    /// True, with the velocity in `v`, when v is the same everywhere and at all times (the
    /// boundary solve then writes it without asking per face). Default: false.
    virtual bool isUniform(Vec3d& /*v*/) const { return false; }

    /// The velocities at a span of points, and their gradients (step h) when `gradients` is not
    /// empty (its size is then that of `xs`): the batch form the stages call. A field that
    /// inverts a map per point (waves) overrides it to invert once per point for both v and G;
    /// the default calls `velocity` and `gradient` per point.
    virtual void sample(std::span<const Vec3d> xs, double t, std::span<Vec3d> velocities, std::span<Mat3d> gradients,
                        double h) const;
};

using MaterialVelocityPtr = std::shared_ptr<const MaterialVelocity>;

/// The same velocity everywhere.
MaterialVelocityPtr makeConstantVelocity(const Vec3d& velocity);
/// Rigid motion: v(x) = linear + omega x (x - centre), omega in rad/s.
MaterialVelocityPtr makeRigidVelocity(const Vec3d& linear, const Vec3d& angular, const Vec3d& centre);

} // namespace fabsim::fab
