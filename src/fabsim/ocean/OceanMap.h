/// @brief The interface every ocean answers: a Lagrangian map from labels to positions
/// [SS17 Sec. 5, eq. 4], its derivatives, and its inverse.
///
/// Conventions (docs/ocean.md, ../shared/reference/ocean-waves.md Sec. 0): z up, still water at
/// z = 0, label l = (x0, y0, h) with h <= 0 the rest depth. X(l, t) is where the label is at t;
/// dX/dt at fixed l is the material velocity. A wave train (WaveTrain) and a spectral ocean
/// (by FFT) both implement it, so the wave FABs (WaveFab.h) and the scene take either. The
/// inverse (the label of an Eulerian point) and the free-surface height are built here once,
/// by Newton on the analytic Jacobian. Implementations are immutable and thread-safe.
#pragma once

#include "fabsim/core/Math.h"

#include <memory>

namespace fabsim::ocean {

/// The inverse lattice's height over still water for a map continued linearly above h = 0
/// (OceanMap::latticeHeight), in units of 1 / k_max: there the continuation's curvature grows
/// as 1 + k h (the vertical field as 1 + k h coth(k d) in finite depth), not e^{kh}. 2.5 is
/// 0.8 m at the default 16-cell band limit of a 0.125 m grid, which covers the FAB bands' 4
/// cells above the surface and a lattice spacing. Measured
/// (bench/RESULTS.md, issue #8): the JONSWAP window's sea interpolates its labels within 0.008
/// cells up to 0.8 m above still water (0.004 at the surface), the same sea at twice its
/// amplitude, near the steepness limit, within 0.06 cells.
inline constexpr double kLinearContinuationHeight = 2.5;

class OceanMap {
public:
    virtual ~OceanMap() = default;

    /// Where label l is at time t and, when `jacobian` is given, d position / d label there.
    virtual void evaluate(const Vec3d& label, double t, Vec3d& x, Mat3d* jacobian) const = 0;
    /// d position / dt at fixed label: the material velocity of the label.
    virtual Vec3d velocity(const Vec3d& label, double t) const = 0;
    /// d velocity / d label.
    virtual Mat3d velocityJacobian(const Vec3d& label, double t) const = 0;
    /// `velocity` and `velocityJacobian` at one label, the same values bit for bit: a map that
    /// gets both from one evaluation (a spectrum's fields and their derivatives) overrides it.
    virtual void velocityAndJacobian(const Vec3d& label, double t, Vec3d& v, Mat3d& g) const
    {
        v = velocity(label, t);
        g = velocityJacobian(label, t);
    }
    /// Upper bound of the material speed for labels in the water with h <= hMax (the material
    /// velocity's labels are clamped to h <= 0, WaveFab.cc; hMax above 0 counts as 0).
    virtual double maxSpeed(double hMax) const = 0;
    /// No point of the surface is further than this from z = 0, and no label moves further.
    virtual double displacementBound() const = 0;
    /// Upper bound of |d displacement / d label| over the water (sum of k a coth(k d) for a wave
    /// train, its corrections' slopes added): below 1 the map cannot fold under the surface.
    virtual double slopeBound() const = 0;
    /// Upper bounds of |displacement| and |d displacement / d label| over labels with heights in
    /// [low, min(high, 0)] (under the still surface: the caller keeps high <= 0), where a map
    /// knows them per depth (a wave train: its terms decay with depth down to its bed); infinite
    /// where it gives none; by default the bounds over the water.
    virtual void boundsBetween(double /*low*/, double /*high*/, double& displacement, double& slope) const
    {
        displacement = displacementBound();
        slope = slopeBound();
    }
    /// True when the map is the identity at all times (no waves).
    virtual bool isStill() const = 0;
    /// The largest wavenumber carried (rad/m; 0 without waves): what sets how finely the map
    /// must be sampled (InverseLattice).
    virtual double maxWavenumber() const = 0;
    /// How high above still water (label h, m) the map may be sampled by an inverse lattice
    /// (InverseLattice.h): above the surface each map continues its own way, and the
    /// continuation's curvature, which the lattice's interpolation error follows, grows with h.
    /// The default, kLinearContinuationHeight / k_max, is for a map continued to first order
    /// above h = 0 (a wave train's and a spectrum's both are, ocean-waves P9); infinite without
    /// waves (an InverseLattice then stops at its spacing).
    double latticeHeight() const;

    Vec3d position(const Vec3d& label, double t) const;
    Mat3d jacobian(const Vec3d& label, double t) const;

    struct Inversion {
        Vec3d label;
        Mat3d jacobian; ///< d position / d label at `label` (or at most 0.1 sqrt(tolerance) from it)
        int iterations = 0;
        bool converged = false; ///< false also where the map folds (det J <= 0)
    };
    /// The label whose position at t is x: Newton to `tolerance` (m; a last step shorter than
    /// 0.1 sqrt(tolerance) is taken without checking its residual). Every point in the water
    /// has one; a point in the air above a steep trough may have none (the h > 0 label surfaces
    /// fold first), and then `converged` is false.
    Inversion label(const Vec3d& x, double t, double tolerance = 1e-10) const;

    /// Free-surface height at horizontal (x, y): Z of the h = 0 label whose horizontal position
    /// is (x, y) (the procedural surface that probes compare against).
    double surfaceHeight(double x, double y, double t) const;
};

using OceanMapPtr = std::shared_ptr<const OceanMap>;

} // namespace fabsim::ocean
