/// @brief Wave FABs: deformed label-space shapes and the wave material velocity.
#include "fabsim/ocean/WaveFab.h"

#include "fabsim/core/Error.h"
#include "fabsim/ocean/EvaluationTimer.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace fabsim::ocean {

namespace {

/// The label of x with h clamped to the water (h <= 0): above the surface the material is the
/// surface's (the map's continuation above h = 0 places labels, it is no flow: its velocity would
/// grow as 1 + k h there, ocean-waves P9). From `lattice` (at t) where it answers, else Newton.
Vec3d waterLabel(const OceanMap& ocean, const Vec3d& x, double t, const InverseLattice* lattice = nullptr)
{
    Vec3d l;
    if (!lattice || !lattice->label(x, l)) {
        const OceanMap::Inversion r = ocean.label(x, t);
        l = r.converged ? r.label : x;
    }
    l[2] = std::min(l[2], 0.0);
    return l;
}

void checkSameOcean(const OceanMapPtr& ocean, const InverseCachePtr& inverse, const char* where)
{
    if (inverse && inverse->ocean() != ocean.get())
        throw InternalError(std::string(where) + ": the inverse lattice's cache belongs to another ocean");
}

/// Material speed bound: labels in the water only, h <= min(0, top of region + displacement bound).
double speedBound(const OceanMap& ocean, const Aabb& region)
{
    return ocean.maxSpeed(std::min(0.0, region.max[2] + ocean.displacementBound()));
}

/// J^{-T}, which maps a label-space normal to an Eulerian one, where J is regular (det > 1e-9).
std::optional<Mat3d> inverseTransposed(const Mat3d& j)
{
    const double det = determinant(j);
    if (!(det > 1e-9)) return std::nullopt;
    return inverse(j, det).transposed();
}

class WaveMaterial final : public fab::MaterialVelocity {
public:
    WaveMaterial(OceanMapPtr ocean, InverseCachePtr inverse) : mOcean(std::move(ocean)), mInverse(std::move(inverse)) {}
    Vec3d velocity(const Vec3d& x, double t) const override
    {
        const EvaluationTimer timer;
        const InverseLattice* lattice = latticeAt(t);
        if (Vec3d v; lattice && (lattice->velocity(x, v) || acrossTheSurface(*lattice, x, t, v, nullptr))) return v;
        return mOcean->velocity(waterLabel(*mOcean, x, t), t);
    }
    Mat3d gradient(const Vec3d& x, double t, double h) const override
    {
        const EvaluationTimer timer;
        const InverseLattice* lattice = latticeAt(t);
        Vec3d v;
        Mat3d g;
        if (lattice && (lattice->velocity(x, v, &g) || acrossTheSurface(*lattice, x, t, v, &g))) return g;
        return gradientAt(mOcean->label(x, t), x, t, h);
    }
    /// One inversion per point gives both v and G (none where the lattice answers), and the
    /// same values as `velocity` and `gradient` point by point.
    void sample(std::span<const Vec3d> xs, double t, std::span<Vec3d> velocities, std::span<Mat3d> gradients,
                double h) const override
    {
        const EvaluationTimer timer;
        const InverseLattice* lattice = latticeAt(t);
        for (size_t n = 0; n < xs.size(); ++n) {
            Mat3d* g = gradients.empty() ? nullptr : &gradients[n];
            if (lattice && (lattice->velocity(xs[n], velocities[n], g) || acrossTheSurface(*lattice, xs[n], t, velocities[n], g)))
                continue;
            const OceanMap::Inversion r = mOcean->label(xs[n], t);
            Vec3d l = r.converged ? r.label : xs[n];
            l[2] = std::min(l[2], 0.0);
            velocities[n] = mOcean->velocity(l, t);
            if (!gradients.empty()) gradients[n] = gradientAt(r, xs[n], t, h);
        }
    }
    Vec3d displacement(const Vec3d& x, double t) const override
    {
        const EvaluationTimer timer;
        return x - mOcean->position(mOcean->label(x, t).label, 0.0);
    }
    double maxSpeed(const Aabb& region, double) const override { return speedBound(*mOcean, region); }
    bool isSteady() const override { return mOcean->isStill(); }
    const OceanMap* ocean() const { return mOcean.get(); }

private:
    const InverseLattice* latticeAt(double t) const { return mInverse ? mInverse->find(t) : nullptr; }

    /// Where the lattice's velocity does not answer (a cell across the surface, whose clamp to
    /// h <= 0 kinks the velocity) but its label does: the velocity exactly at the interpolated
    /// label clamped to the water, and G = (d v / d l) J^{-1} with the interpolated J^{-1} (the
    /// lattice's own G is second order too). One map evaluation instead of Newton's three to
    /// four with their Jacobians; the label's error is the lattice's (InverseLattice.h).
    bool acrossTheSurface(const InverseLattice& lattice, const Vec3d& x, double t, Vec3d& v, Mat3d* gradient) const
    {
        Vec3d l;
        Mat3d inverseJacobian;
        if (!lattice.label(x, l, gradient ? &inverseJacobian : nullptr)) return false;
        const bool above = l[2] > 0.0; // the surface's velocity continues upward: no h dependence
        l[2] = std::min(l[2], 0.0);
        if (!gradient) {
            v = mOcean->velocity(l, t);
            return true;
        }
        Mat3d vl;
        mOcean->velocityAndJacobian(l, t, v, vl);
        if (above)
            for (int i = 0; i < 3; ++i) vl.m[i][2] = 0.0;
        *gradient = vl * inverseJacobian;
        return true;
    }

    /// Analytic: d v / d x = (d v / d l) J^{-1} (one inversion instead of six velocity samples).
    Mat3d gradientAt(const OceanMap::Inversion& r, const Vec3d& x, double t, double h) const
    {
        const double det = determinant(r.jacobian);
        if (!r.converged || !(det > 1e-9)) return MaterialVelocity::gradient(x, t, h);
        Vec3d l = r.label;
        const bool above = l[2] > 0.0; // the surface's velocity continues upward: no h dependence
        l[2] = std::min(l[2], 0.0);
        Mat3d vl = mOcean->velocityJacobian(l, t);
        if (above)
            for (int i = 0; i < 3; ++i) vl.m[i][2] = 0.0;
        // Row i of G solves J^T g_i = (row i of d v / d l).
        const Mat3d jt = r.jacobian.transposed();
        Mat3d g;
        for (int i = 0; i < 3; ++i) g.setRow(i, solve(jt, vl.row(i), det));
        return g;
    }

    OceanMapPtr mOcean;
    InverseCachePtr mInverse;
};

/// The Fig. 9b mistake of carrying the surface velocity down to every depth (no e^{kh}).
class SurfaceOnlyMaterial final : public fab::MaterialVelocity {
public:
    explicit SurfaceOnlyMaterial(OceanMapPtr ocean) : mOcean(std::move(ocean)) {}
    Vec3d velocity(const Vec3d& x, double t) const override
    {
        const EvaluationTimer timer;
        Vec3d l = mOcean->label(x, t).label;
        l[2] = 0.0;
        return mOcean->velocity(l, t);
    }
    double maxSpeed(const Aabb&, double) const override { return mOcean->maxSpeed(0.0); }

private:
    OceanMapPtr mOcean;
};

/// Velocity of the shape point at x: the material's, plus the label motion mapped by J; from
/// `lattice` (at t) where it answers.
Vec3d shapeVelocity(const OceanMap& ocean, const MovingShape& labelShape, const RigidState& state, const Vec3d& x,
                    double t, const InverseLattice* lattice)
{
    Vec3d v;
    if (lattice && labelShape.motion.isStatic() && lattice->velocity(x, v)) return v;
    const Vec3d l = waterLabel(ocean, x, t, lattice);
    v = ocean.velocity(l, t);
    if (!labelShape.motion.isStatic()) v += ocean.jacobian(l, t) * labelShape.motion.pointVelocity(state, l);
    return v;
}

/// Labels of the points of a world region: within the map's largest displacement of it.
Aabb labelRegion(const OceanMap& ocean, const Aabb& region) { return region.expanded(ocean.displacementBound()); }

/// |J V| <= (1 + slope bound) |V| for labels in the water (sum k a coth(k d) for a wave train).
double shapeSpeedBound(const OceanMap& ocean, const MovingShape& labelShape, double t0, double t1, const Aabb& region)
{
    const double carried =
        labelShape.motion.isStatic() ? 0.0 : labelShape.motion.maxPointSpeed(t0, t1, labelRegion(ocean, region));
    return speedBound(ocean, region) + (1.0 + ocean.slopeBound()) * carried;
}

/// True when the label shape at state s lies in the water, h <= 0: its own top is at or below
/// h = 0 and the motion turns it about the vertical only and lifts it by nothing (then the top
/// is the local top plus the translation, whatever the shape's horizontal extent).
bool inTheWater(const MovingShape& shape, const RigidState& s)
{
    const Mat3d& r = s.rotation;
    const bool upright = r.m[2][2] == 1.0 && r.m[0][2] == 0.0 && r.m[1][2] == 0.0 && r.m[2][0] == 0.0 && r.m[2][1] == 0.0;
    return upright && shape.shape->bounds().max[2] + s.translate[2] <= 0.0;
}

/// The deformed shape frozen at t; its velocity is the shape's (the material's for a label-static shape).
class WaveBoundary final : public BoundaryField {
public:
    WaveBoundary(OceanMapPtr ocean, const MovingShape& labelShape, double t, InverseCachePtr inverse, bool makeLattice)
        : mShape(ocean, labelShape, t, std::move(inverse), makeLattice), mOcean(ocean), mLabelShape(labelShape),
          mState(labelShape.motion.at(t))
    {
    }
    double signedDistance(const Vec3d& x) const override { return mShape.signedDistance(x); }
    double sideOf(const Vec3d& x) const override { return mShape.sideOf(x); }
    double distanceBound(const Vec3d& x) const override { return mShape.distanceBound(x); }
    Vec3d velocity(const Vec3d& x) const override
    {
        const EvaluationTimer timer;
        return shapeVelocity(*mOcean, mLabelShape, mState, x, mShape.time(), mShape.lattice());
    }
    Aabb bounds() const override { return mShape.bounds(); }
    double maxSpeed(const Aabb& region) const override
    {
        return shapeSpeedBound(*mOcean, mLabelShape, mShape.time(), mShape.time(), region);
    }

private:
    DeformedShape mShape;
    OceanMapPtr mOcean;
    MovingShape mLabelShape;
    RigidState mState;
};

class WaveFabShape final : public fab::FabShape {
public:
    WaveFabShape(OceanMapPtr ocean, MovingShape labelShape, InverseCachePtr inverse)
        : mOcean(std::move(ocean)), mLabelShape(std::move(labelShape)), mInverse(std::move(inverse))
    {
    }
    /// Frozen for the stages: the first query makes the cache's lattice at t.
    fab::BoundaryPtr at(double t) const override { return std::make_shared<WaveBoundary>(mOcean, mLabelShape, t, mInverse, true); }
    /// For a few queries between the step's ends, or for the output thread: a lattice only if
    /// the cache holds one at t now (the cache is not changed).
    fab::BoundaryPtr sampleAt(double t) const override
    {
        return std::make_shared<WaveBoundary>(mOcean, mLabelShape, t, mInverse, false);
    }
    fab::BoundaryPtr outputAt(double t) const override { return sampleAt(t); }
    Vec3d velocity(const Vec3d& x, double t) const override
    {
        const EvaluationTimer timer;
        return shapeVelocity(*mOcean, mLabelShape, mLabelShape.motion.at(t), x, t, mInverse ? mInverse->find(t) : nullptr);
    }
    bool isStatic() const override { return mOcean->isStill() && mLabelShape.motion.isStatic(); }
    double maxSpeed(double t0, double t1, const Aabb& region) const override
    {
        return shapeSpeedBound(*mOcean, mLabelShape, t0, t1, region);
    }
    /// On its own ocean's material the shape velocity is the material's plus J V (shapeVelocity),
    /// so only the label motion moves material through it: |J V| <= (1 + slope bound) |V|.
    double maxSpeedRelativeTo(const fab::MaterialVelocity& material, double t0, double t1,
                              const Aabb& region) const override
    {
        const auto* wave = dynamic_cast<const WaveMaterial*>(&material);
        if (!wave || wave->ocean() != mOcean.get()) return -1.0;
        if (mLabelShape.motion.isStatic()) return 0.0;
        return (1.0 + mOcean->slopeBound()) * mLabelShape.motion.maxPointSpeed(t0, t1, labelRegion(*mOcean, region));
    }

    /// Air (label h > 0) never enters a label shape that lies in the water (h <= 0 at the
    /// step's ends and middle) on its own ocean: it moves with the surface's velocity, so it
    /// stays above the surface (counted in the moving swell window: of 160,000 air candidates
    /// followed in sub-steps, none entered).
    bool mayEnter(const fab::MaterialVelocity& material, const Vec3d& x, double t0, double t1) const override
    {
        const auto* wave = dynamic_cast<const WaveMaterial*>(&material);
        if (!wave || wave->ocean() != mOcean.get()) return true;
        for (const double t : {t0, 0.5 * (t0 + t1), t1})
            if (!inTheWater(mLabelShape, mLabelShape.motion.at(t))) return true;
        const EvaluationTimer timer;
        Vec3d l;
        if (const InverseLattice* lattice = mInverse ? mInverse->find(t0) : nullptr; lattice && lattice->label(x, l))
            return l[2] <= 0.0;
        const OceanMap::Inversion r = mOcean->label(x, t0);
        return r.converged && r.label[2] <= 0.0; // no label: the air over a steep trough
    }

    /// leavingMaterial answers, and mayEnter is false in the air, whenever the label shape lies in
    /// the water at the step's ends and middle on its own ocean.
    bool seedsFromLabels(const fab::MaterialVelocity& material, double t0, double t1) const override
    {
        const auto* wave = dynamic_cast<const WaveMaterial*>(&material);
        if (!wave || wave->ocean() != mOcean.get()) return false;
        const RigidMotion& m = mLabelShape.motion;
        return inTheWater(mLabelShape, m.at(t0)) && inTheWater(mLabelShape, m.at(0.5 * (t0 + t1))) &&
               inTheWater(mLabelShape, m.at(t1));
    }

    /// On its own ocean the material keeps its label, so in label space it stands still and only
    /// the label shape moves. A ball's material has its labels within the map's largest
    /// displacement of the ball (labelRegion); where the label shape there is inside, outside,
    /// or half-spaces that its translation does not move toward the material (a window's
    /// still-sea surface as the window slides along it, away from its walls), no label
    /// leaves it, and the air never enters (mayEnter): nothing to seed. The label motion must
    /// be translations over the step, as for a rigid FAB (RigidFabShape::keepsMaterialNear).
    void keepsMaterialNear(const fab::MaterialVelocity& material, std::span<const Ball> balls, double t0, double t1,
                           std::span<uint8_t> keeps) const override
    {
        std::fill(keeps.begin(), keeps.end(), uint8_t(0));
        if (balls.empty() || !seedsFromLabels(material, t0, t1)) return;
        const RigidMotion& m = mLabelShape.motion;
        std::vector<Vec3d> pieces;
        if (!m.translationsOver(t0, t1, pieces)) return;
        const RigidState s0 = m.at(t0);
        double shapeSpeed = 0.0;
        for (const Vec3d& v : pieces) shapeSpeed = std::max(shapeSpeed, length(v));
        // The reach covers leavingMaterial's slack too: it names labels within kLabelSlack of
        // the label shape's surface at the step's ends (decided then with the FAB itself).
        const double travel = shapeSpeed * (t1 - t0), displacement = mOcean->displacementBound();
        const double slack = kLabelSlack * displacement;
        std::vector<Vec3d> normals;
        for (size_t b = 0; b < balls.size(); ++b) {
            const Vec3d local = m.toLocal(s0, balls[b].centre);
            const double reach = balls[b].radius + displacement + travel + slack;
            const LocalForm form = mLabelShape.shape->localForm(local, reach);
            if (form.kind == LocalForm::Kind::Inside || form.kind == LocalForm::Kind::Outside) {
                keeps[b] = 1;
                continue;
            }
            normals.clear();
            if (form.kind == LocalForm::Kind::Plane) normals.push_back(form.normal);
            else if (!mLabelShape.shape->localHalfSpaces(local, reach, normals)) continue;
            // A still label's distance to a plane moving at v changes at -dot(v, n).
            const auto crossesOutward = [&](const Vec3d& localNormal) {
                const Vec3d n = s0.rotation * localNormal;
                return std::any_of(pieces.begin(), pieces.end(), [&](const Vec3d& v) { return dot(v, n) < 0.0; });
            };
            keeps[b] = std::none_of(normals.begin(), normals.end(), crossesOutward);
        }
    }

    /// The label lattice: (n + 1/2) stratum from the domain's corner across, and below the still
    /// sea (h = 0) down, so its top stratum lies about half a stratum under the surface. The
    /// labels the label shape may give up over the step (inside at t0 within kLabelSlack of its
    /// surface, outside at t1 within it, and moved relative to it: the slack covers the inverse
    /// lattice's label error, so that the seeding decides inside and outside with the same
    /// lattices as the deletion), at X(label, t0) and X(label, t1), from the cell X(label, t0)
    /// lies in.
    bool leavingMaterial(const fab::MaterialVelocity& material, const GridSpec& spec, const Vec3i& cell, double stratum,
                         double t0, double t1, std::vector<std::pair<Vec3d, Vec3d>>& out) const override
    {
        const auto* wave = dynamic_cast<const WaveMaterial*>(&material);
        if (!wave || wave->ocean() != mOcean.get()) return false;
        // Only the water keeps its label (above h = 0 the material takes the surface's velocity).
        const RigidState s0 = mLabelShape.motion.at(t0), s1 = mLabelShape.motion.at(t1);
        if (!inTheWater(mLabelShape, s0) || !inTheWater(mLabelShape, s1)) return false;
        const EvaluationTimer timer;
        const InverseLattice* lattice = mInverse ? mInverse->find(t0) : nullptr;
        // The label of a point of the cell and d label / d x there: the centre, or, where the
        // centre is in the air with no label (over a steep trough), the point of its column just
        // under the surface.
        const Vec3d centre = spec.cellCenter(cell[0], cell[1], cell[2]);
        const auto labelAt = [&](const Vec3d& x, Vec3d& l, Mat3d& inverse) {
            if (lattice && lattice->label(x, l, &inverse)) return true;
            const OceanMap::Inversion r = mOcean->label(x, t0);
            const double det = determinant(r.jacobian);
            if (!r.converged || !(det > 1e-6)) return false;
            l = r.label;
            inverse = fabsim::inverse(r.jacobian, det);
            return true;
        };
        Vec3d at = centre, lc;
        Mat3d inverse;
        if (!labelAt(at, lc, inverse)) {
            at[2] = std::min(at[2], mOcean->surfaceHeight(at[0], at[1], t0) - 0.01 * spec.dx);
            if (!labelAt(at, lc, inverse)) return false; // the seeding's own candidates
        }
        // The cell's labels: within J^{-1} of the cell's half extent (and of the step to `at`) of
        // lc, give or take the map's curvature over the cell (for a Gerstner wave of steepness
        // k a, under k (k a) / (1 - k a)^3 (0.87 dx)^2 / 2: 0.21 dx at k a = 0.5 and 16 cells per
        // wavelength) and the lattice's error: the margin.
        const double margin = 0.5 * spec.dx;
        int lo[3], hi[3];
        const Vec3d origin(spec.origin[0], spec.origin[1], 0.0);
        for (int a = 0; a < 3; ++a) {
            double half = margin;
            for (int b = 0; b < 3; ++b) half += std::abs(inverse.m[a][b]) * (0.5 * spec.dx + std::abs(at[b] - centre[b]));
            lo[a] = int(std::ceil((lc[a] - half - origin[a]) / stratum - 0.5));
            hi[a] = int(std::floor((lc[a] + half - origin[a]) / stratum - 0.5));
        }
        hi[2] = std::min(hi[2], -1); // the water: h <= 0
        const double slack = kLabelSlack * mOcean->displacementBound();
        for (int nz = lo[2]; nz <= hi[2]; ++nz)
            for (int ny = lo[1]; ny <= hi[1]; ++ny)
                for (int nx = lo[0]; nx <= hi[0]; ++nx) {
                    const Vec3d l = origin + Vec3d(nx + 0.5, ny + 0.5, nz + 0.5) * stratum;
                    // A label whose distance the motion leaves unchanged (along the still sea,
                    // far from the moving walls) stays where it is.
                    const double d0 = mLabelShape.signedDistance(s0, l), d1 = mLabelShape.signedDistance(s1, l);
                    if (!(d0 < slack) || d1 < -slack || d0 == d1) continue;
                    const Vec3d x0 = mOcean->position(l, t0);
                    const Vec3d f = spec.worldToIndex(x0); // not clamped: a point outside the grid is no cell's
                    if (int(std::floor(f[0])) != cell[0] || int(std::floor(f[1])) != cell[1] || int(std::floor(f[2])) != cell[2])
                        continue;
                    out.emplace_back(x0, mOcean->position(l, t1));
                }
        return true;
    }

private:
    /// Of the waves' displacement bound (the sum of their amplitudes): well over the inverse
    /// lattice's label error (0.8% of each amplitude at 8 nodes per wavelength, 6% at 4).
    static constexpr double kLabelSlack = 0.1;

    OceanMapPtr mOcean;
    MovingShape mLabelShape;
    InverseCachePtr mInverse;
};

/// d eta / dt by central differences (the exported surface carries no orbital velocity).
double surfaceRise(const OceanMap& ocean, double x, double y, double t)
{
    const double h = 1e-4;
    return (ocean.surfaceHeight(x, y, t + h) - ocean.surfaceHeight(x, y, t - h)) / (2 * h);
}

class HeightFieldBoundary final : public BoundaryField {
public:
    HeightFieldBoundary(OceanMapPtr ocean, ShapePtr labelShape, double t)
        : mOcean(std::move(ocean)), mLabelShape(std::move(labelShape)), mTime(t)
    {
    }
    double signedDistance(const Vec3d& x) const override
    {
        const EvaluationTimer timer;
        return mLabelShape->signedDistance({x[0], x[1], x[2] - mOcean->surfaceHeight(x[0], x[1], mTime)});
    }
    Vec3d velocity(const Vec3d& x) const override
    {
        const EvaluationTimer timer;
        return {0.0, 0.0, surfaceRise(*mOcean, x[0], x[1], mTime)};
    }
    Aabb bounds() const override { return mLabelShape->bounds().expanded(mOcean->displacementBound()); }
    double maxSpeed(const Aabb&) const override { return mOcean->maxSpeed(0.0); }
    bool closesCells() const override { return true; }

private:
    OceanMapPtr mOcean;
    ShapePtr mLabelShape;
    double mTime;
};

class HeightFieldFabShape final : public fab::FabShape {
public:
    HeightFieldFabShape(OceanMapPtr ocean, ShapePtr labelShape) : mOcean(std::move(ocean)), mLabelShape(std::move(labelShape)) {}
    fab::BoundaryPtr at(double t) const override { return std::make_shared<HeightFieldBoundary>(mOcean, mLabelShape, t); }
    Vec3d velocity(const Vec3d& x, double t) const override
    {
        const EvaluationTimer timer;
        return {0.0, 0.0, surfaceRise(*mOcean, x[0], x[1], t)};
    }
    bool isStatic() const override { return mOcean->isStill(); }
    double maxSpeed(double, double, const Aabb&) const override { return mOcean->maxSpeed(0.0); }

private:
    OceanMapPtr mOcean;
    ShapePtr mLabelShape;
};

} // namespace

fab::FabShapePtr makeHeightFieldFabShape(OceanMapPtr ocean, ShapePtr labelShape)
{
    return std::make_shared<HeightFieldFabShape>(std::move(ocean), std::move(labelShape));
}

fab::MaterialVelocityPtr makeWaveMaterial(OceanMapPtr ocean, MaterialDepth depth, InverseCachePtr inverse)
{
    checkSameOcean(ocean, inverse, "makeWaveMaterial");
    if (depth == MaterialDepth::SurfaceOnly) return std::make_shared<SurfaceOnlyMaterial>(std::move(ocean));
    return std::make_shared<WaveMaterial>(std::move(ocean), std::move(inverse));
}

DeformedShape::DeformedShape(OceanMapPtr ocean, MovingShape labelShape, double t, std::shared_ptr<const InverseLattice> lattice)
    : mOcean(std::move(ocean)), mLabelShape(std::move(labelShape)), mState(mLabelShape.motion.at(t)), mTime(t),
      mLattice(std::move(lattice))
{
    if (mLattice && mLattice->time() != t) throw InternalError("DeformedShape: the inverse lattice is of another time");
    setDeepReach();
}

DeformedShape::DeformedShape(OceanMapPtr ocean, MovingShape labelShape, double t, InverseCachePtr cache, bool make)
    : mOcean(std::move(ocean)), mLabelShape(std::move(labelShape)), mState(mLabelShape.motion.at(t)), mTime(t)
{
    if (cache) {
        checkSameOcean(mOcean, cache, "DeformedShape");
        // The lattice the cache holds now, so that a shape handed to another thread (the outputs')
        // never changes the cache the stages read; else, if `make`, the one its first query makes.
        mLattice = cache->held(t);
        if (!mLattice && make) mCache = std::move(cache);
    }
    setDeepReach();
}

namespace {
/// How far a lattice-interpolated label can lie from x for a map that moves labels by at most
/// `displacement`: the lattice's label error is at most 0.8% of the amplitudes at 8 nodes per
/// wavelength and 6% at 4, the fewest a scene may ask (InverseLattice.h), so a tenth of the
/// displacement and a millimetre (Newton's and the rounding's) cover it.
double labelReach(double displacement) { return 1.1 * displacement + 1e-3; }
} // namespace

void DeformedShape::setDeepReach()
{
    // x's label lies within labelReach of x, a lattice node's within it of the node, and the
    // cell's nodes within 2 H of x. displacementBound is the largest over the water.
    const double spacing = mCache ? mCache->spacing() : (mLattice ? mLattice->spacing() : 0.0);
    mDeepReach = labelReach(mOcean->displacementBound()) + 2.0 * spacing;
}

const InverseLattice* DeformedShape::lattice() const
{
    if (!mCache) return mLattice.get();
    if (const InverseLattice* taken = mLatticeTaken.load(std::memory_order_acquire)) return taken;
    const std::lock_guard lock(mLatticeMutex); // not std::call_once: a throwing make must not hang the others
    if (!mLattice) mLattice = mCache->at(mTime);
    mLatticeTaken.store(mLattice.get(), std::memory_order_release);
    return mLattice.get();
}

Vec3d DeformedShape::labelOf(const Vec3d& x) const
{
    const EvaluationTimer timer;
    Vec3d l;
    if (const InverseLattice* lattice = this->lattice(); lattice && lattice->label(x, l)) return l;
    const OceanMap::Inversion r = mOcean->label(x, mTime);
    return r.converged ? r.label : Vec3d(x[0], x[1], std::min(x[2], 0.0));
}

double DeformedShape::signedDistance(const Vec3d& x) const
{
    const EvaluationTimer timer;
    // grad_x d = J^{-T} grad_l d, so |grad_x d| = |J^{-T} g|. Each of the label shape's features
    // is mapped by its own normal (Shape::mappedDistance): a label distance over the norm of the
    // nearest feature's gradient alone would jump where the nearest feature changes (a
    // window's two walls, whose normals J^{-T} stretches differently), and FabBand's tiles
    // assume a 1.5-Lipschitz distance. From the lattice, the zero level moves by the label's
    // error only; the normalisation takes the interpolated J^{-1} (second order: within 4% of
    // |d| above a steep wave's surface), and near the zero level J exact at the label (one map
    // evaluation).
    Vec3d l;
    Mat3d inverseJacobian;
    const InverseLattice* lattice = this->lattice();
    if (lattice && lattice->label(x, l, &inverseJacobian)) {
        Mat3d m = inverseJacobian.transposed();
        const double interpolated = mLabelShape.mappedDistance(mState, l, m);
        // Within a lattice cell of the zero level (by the mapped distance itself, so that the
        // blend's weight does not jump either) J exact at the label, blended into the
        // interpolated J^{-1} over the second half so that the distance stays continuous.
        const double s = std::abs(interpolated) / lattice->spacing();
        if (!(s < 1.0)) return interpolated;
        const std::optional<Mat3d> exact = inverseTransposed(mOcean->jacobian(l, mTime));
        if (!exact) return interpolated;
        const double w = std::clamp(2.0 * s - 1.0, 0.0, 1.0);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) m.m[r][c] = (1.0 - w) * exact->m[r][c] + w * m.m[r][c];
        return mLabelShape.mappedDistance(mState, l, m);
    }
    const OceanMap::Inversion r = mOcean->label(x, mTime);
    if (!r.converged) // in the air above a steep trough: outside every shape within h <= 0
        return std::max(x[2] - mOcean->surfaceHeight(x[0], x[1], mTime), 1e-6);
    // Each of the label shape's features mapped by its own normal, as above.
    if (const std::optional<Mat3d> m = inverseTransposed(r.jacobian)) return mLabelShape.mappedDistance(mState, r.label, *m);
    return mLabelShape.signedDistance(mState, r.label); // the map folds here: the sign only
}

double DeformedShape::sideOf(const Vec3d& x) const
{
    const EvaluationTimer timer;
    // The same label and label distance as signedDistance, so the same sign and the same zeros.
    Vec3d l;
    const InverseLattice* lattice = this->lattice();
    if (lattice && lattice->label(x, l)) return mLabelShape.signedDistance(mState, l);
    const OceanMap::Inversion r = mOcean->label(x, mTime);
    if (!r.converged) return std::max(x[2] - mOcean->surfaceHeight(x[0], x[1], mTime), 1e-6);
    return mLabelShape.signedDistance(mState, r.label);
}

double DeformedShape::distanceBound(const Vec3d& x) const
{
    // No label of x or of a lattice node around it lies higher than `top` or lower than `bottom`
    // (mDeepReach), and those labels must be in the water, under the still surface.
    const double top = x[2] + mDeepReach, bottom = x[2] - mDeepReach;
    if (!(top <= 0.0)) return 0.0;
    double displacement, slope;
    mOcean->boundsBetween(bottom, top, displacement, slope);
    // Past s = 0.9 the bound would be a tenth of the distance or less (no tile it could decide
    // is worth the query it saves), and the map nears its fold.
    if (!(slope < 0.9) || !std::isfinite(displacement)) return 0.0;
    const double reach = labelReach(displacement);
    const double d = mLabelShape.signedDistance(mState, x);
    if (!(std::abs(d) > reach)) return 0.0;
    // 0.99: the rounding of the interpolated J^{-1} and of the normalisation.
    return std::copysign((std::abs(d) - reach) * (1.0 - slope) * 0.99, d);
}

Aabb DeformedShape::bounds() const
{
    const Aabb b = mLabelShape.bounds(mState);
    if (b.isEmpty()) return b;
    return b.expanded(mOcean->displacementBound() * 1.01);
}

fab::FabShapePtr makeWaveFabShape(OceanMapPtr ocean, MovingShape labelShape, InverseCachePtr inverse)
{
    checkSameOcean(ocean, inverse, "makeWaveFabShape");
    return std::make_shared<WaveFabShape>(std::move(ocean), std::move(labelShape), std::move(inverse));
}

} // namespace fabsim::ocean
