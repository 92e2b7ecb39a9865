/// @brief FAB boundary fields, the liquid union, the material set update and damping [SS17 Sec. 4].
#include "fabsim/fab/Fab.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/core/Strata.h"

#include <tbb/parallel_for.h>

namespace fabsim::fab {

Vec3d Fab::materialVelocity(const Vec3d& x, double t) const
{
    return material ? material->velocity(x, t) : shape->velocity(x, t);
}

Mat3d Fab::materialGradient(const Vec3d& x, double t, double h) const
{
    return material ? material->gradient(x, t, h) : shape->velocityGradient(x, t, h);
}

Vec3d Fab::materialDisplacement(const Vec3d& x, double t) const
{
    return material ? material->displacement(x, t) : shape->velocity(x, t) * t;
}

double Fab::maxShapeSpeed(double t) const { return shape->at(t)->maxSpeed(); }

double Fab::maxMaterialSpeed(double t) const
{
    const BoundaryPtr now = shape->at(t);
    return material ? material->maxSpeed(now->bounds(), t) : now->maxSpeed();
}

std::vector<BoundaryPtr> fabShapesAt(const std::vector<Fab>& fabs, double t)
{
    std::vector<BoundaryPtr> shapes;
    for (const Fab& f : fabs) shapes.push_back(f.shape->at(t));
    return shapes;
}

size_t MaterialSetReport::seeded() const
{
    size_t n = 0;
    for (const FabCounts& c : perFab) n += c.seeded;
    return n;
}

size_t MaterialSetReport::deleted() const
{
    size_t n = killed;
    for (const FabCounts& c : perFab) n += c.deleted;
    return n;
}

BoundaryList fabBoundaries(const std::vector<Fab>& fabs, double t)
{
    BoundaryList list;
    for (const Fab& f : fabs) list.push_back(std::make_shared<FabBoundary>(f, t));
    return list;
}

void uniteWithFabs(const std::vector<Fab>& fabs, double t, MacGrid& grid)
{
    if (fabs.empty()) return;
    const GridSpec& spec = grid.spec();
    Array3<double>& phi = grid.liquidPhi();
    const std::vector<BoundaryPtr> shapes = fabShapesAt(fabs, t);
    parallelForLayers(spec.resolution[2], [&](int k) {
        for (int j = 0; j < spec.resolution[1]; ++j)
            for (int i = 0; i < spec.resolution[0]; ++i) {
                const Vec3d x = spec.cellCenter(i, j, k);
                for (size_t f = 0; f < fabs.size(); ++f)
                    phi(i, j, k) = std::min(phi(i, j, k), shapes[f]->signedDistance(x));
            }
    });
}

void appendSurfaceGhosts(Particles& particles, const std::vector<Fab>& fabs, double t, const GridSpec& spec,
                         int particlesPerCell, double depth, const Array3<uint8_t>& wanted)
{
    const Aabb domain{spec.origin, spec.maxCorner()};
    for (const Fab& fab : fabs) {
        const BoundaryPtr shape = fab.shape->at(t);
        const Aabb region = shape->bounds().intersected(domain.expanded(depth));
        if (region.isEmpty()) continue;
        Vec3i lo, hi;
        spec.cellRange(region, lo, hi);
        std::vector<std::vector<Vec3d>> layers(size_t(std::max(0, hi[2] - lo[2])));
        tbb::parallel_for(lo[2], hi[2], [&](int k) {
            for (int j = lo[1]; j < hi[1]; ++j)
                for (int i = lo[0]; i < hi[0]; ++i) {
                    if (!wanted(i, j, k)) continue;
                    const double dc = shape->signedDistance(spec.cellCenter(i, j, k));
                    if (dc > 0.87 * spec.dx || dc < -depth - 0.87 * spec.dx) continue;
                    forEachStratumPoint(spec, {i, j, k}, particlesPerCell, 0, 0.0, Vec3d(0.0), [&](const Vec3d& x) {
                        const double d = shape->signedDistance(x);
                        if (d < 0.0 && d >= -depth) layers[size_t(k - lo[2])].push_back(x);
                    });
                }
        });
        for (const auto& l : layers)
            for (const Vec3d& x : l) particles.append(x, Vec3d(0.0));
    }
}

namespace {

/// Which FAB (index) contains x at the given states, or -1.
int containingFab(const std::vector<BoundaryPtr>& shapes, const Vec3d& x)
{
    for (size_t f = 0; f < shapes.size(); ++f)
        if (shapes[f]->signedDistance(x) < 0.0) return int(f);
    return -1;
}

/// True when a cell within `reach` cells (a box) of c is air (liquid phi > 0).
bool airWithin(const Array3<double>& phi, const Vec3i& c, int reach)
{
    const Vec3i n = phi.size();
    for (int k = std::max(0, c[2] - reach); k <= std::min(n[2] - 1, c[2] + reach); ++k)
        for (int j = std::max(0, c[1] - reach); j <= std::min(n[1] - 1, c[1] + reach); ++j)
            for (int i = std::max(0, c[0] - reach); i <= std::min(n[0] - 1, c[0] + reach); ++i)
                if (phi(i, j, k) > 0.0) return true;
    return false;
}

struct Candidate {
    Vec3d x, v;
    Mat3d c;
    uint32_t fab;
};

} // namespace

MaterialSetReport updateMaterialSet(Particles& particles, const std::vector<Fab>& fabs, const std::optional<Aabb>& killBox,
                                    const GridSpec& spec, const BoundaryList& solids, const SeedingSettings& seeding,
                                    double t, double dt, uint64_t step)
{
    MaterialSetReport report;
    report.perFab.resize(fabs.size());
    if (fabs.empty() && !killBox) return report;
    const double t1 = t + dt;
    const std::vector<BoundaryPtr> before = fabShapesAt(fabs, t), after = fabShapesAt(fabs, t1);

    // 1. Deletion: particles that end inside a FAB, or outside the kill box.
    const std::vector<Vec3d>& xs = particles.position();
    std::vector<uint8_t> remove(xs.size(), 0);
    std::vector<int32_t> owner(xs.size(), -1);
    parallelFor(0, xs.size(), [&](size_t p) {
        if (killBox && !killBox->contains(xs[p])) {
            remove[p] = 1;
            return;
        }
        owner[p] = containingFab(after, xs[p]);
        remove[p] = owner[p] >= 0;
    }, 4096);
    for (size_t p = 0; p < xs.size(); ++p) {
        if (!remove[p]) continue;
        if (owner[p] >= 0) ++report.perFab[size_t(owner[p])].deleted;
        else ++report.killed;
    }
    particles.removeFlagged(remove);

    // 2. Seeding [SS17 Fig. 7]: temporary particles in the band of each FAB at t, as deep as the
    // material can travel relative to the surface in dt plus a margin; advected with the material
    // velocity; kept if they end outside every FAB (and in the domain, kill box, out of solids).
    const Aabb domain{spec.origin, spec.maxCorner()};
    const double h = 0.25 * spec.dx;
    for (size_t fi = 0; fi < fabs.size(); ++fi) {
        const Fab& fab = fabs[fi];
        const double band = (fab.maxMaterialSpeed(t) + fab.maxShapeSpeed(t)) * dt + fab.bandMargin * spec.dx;
        // One cell more all round: lattice points carried by the material leave their cell.
        const Aabb region = before[fi]->bounds().expanded(spec.dx).intersected(domain);
        if (region.isEmpty()) continue;
        Vec3i lo, hi;
        spec.cellRange(region, lo, hi);
        const uint64_t key = hashMix(seeding.seed ^ hashMix(step * 0x9e3779b97f4a7c15ull + fi));
        // A cell centre this far from the band can still hold band points (jittered, or carried).
        const double reach = band + 0.87 * spec.dx, carriedReach = 1.75 * spec.dx;
        const double stratum = stratumSpacing(spec.dx, seeding.particlesPerCell);
        std::vector<std::vector<Candidate>> layers(size_t(std::max(0, hi[2] - lo[2])));
        std::vector<size_t> temporaries(layers.size(), 0);
        tbb::parallel_for(lo[2], hi[2], [&](int k) {
            std::vector<Candidate>& out = layers[size_t(k - lo[2])];
            for (int j = lo[1]; j < hi[1]; ++j)
                for (int i = lo[0]; i < hi[0]; ++i) {
                    const Vec3d centre = spec.cellCenter(i, j, k);
                    const double dc = before[fi]->signedDistance(centre);
                    if (dc > carriedReach || dc < -reach - 0.87 * spec.dx) continue;
                    // Near the free surface (air within the surface kernel's reach) new particles
                    // sit on the stratum lattice, unjittered so that the particle surface stays
                    // flat, and carried by the material displacement so that each lattice point
                    // of material crosses the FAB surface once (no aliasing with the flux).
                    const bool nearAir = seeding.liquidPhi && airWithin(*seeding.liquidPhi, {i, j, k}, 2);
                    if (!nearAir && (dc > 0.87 * spec.dx || dc < -reach)) continue;
                    Vec3d shift(0.0);
                    if (nearAir) {
                        const Vec3d moved = fab.materialDisplacement(centre, t);
                        for (int a = 0; a < 3; ++a) shift[a] = moved[a] - stratum * std::floor(moved[a] / stratum);
                    }
                    forEachStratumPoint(spec, {i, j, k}, seeding.particlesPerCell, key, nearAir ? 0.0 : seeding.jitter,
                                        Vec3d(0.0),
                                        [&](Vec3d x0) {
                                            x0 += shift;
                                            const double d0 = before[fi]->signedDistance(x0);
                                            if (d0 >= 0.0 || d0 < -band) return;
                                            ++temporaries[size_t(k - lo[2])];
                                            // Midpoint rule in time through the material velocity.
                                            const Vec3d mid = x0 + fab.materialVelocity(x0, t) * (0.5 * dt);
                                            const Vec3d x1 = x0 + fab.materialVelocity(mid, t + 0.5 * dt) * dt;
                                            if (!domain.contains(x1) || (killBox && !killBox->contains(x1))) return;
                                            if (containingFab(after, x1) >= 0) return;
                                            for (const auto& s : solids)
                                                if (s->signedDistance(x1) <= 0.0) return;
                                            Candidate c{x1, fab.materialVelocity(x1, t1), Mat3d(), uint32_t(fi)};
                                            if (seeding.withAffine) c.c = fab.materialGradient(x1, t1, h);
                                            out.push_back(c);
                                        });
                }
        });
        for (size_t l = 0; l < layers.size(); ++l) {
            report.temporary += temporaries[l];
            for (const Candidate& c : layers[l]) particles.append(c.x, c.v, c.c);
            report.perFab[fi].seeded += layers[l].size();
        }
    }
    return report;
}

void applyDamping(Particles& particles, const std::vector<Fab>& fabs, double t, double dt)
{
    for (const Fab& fab : fabs) {
        const Damping& d = fab.damping;
        if (d.width <= 0.0 || d.strength <= 0.0) continue;
        const BoundaryPtr shape = fab.shape->at(t);
        std::vector<Vec3d>& xs = particles.position();
        std::vector<Vec3d>& vs = particles.velocity();
        parallelFor(0, xs.size(), [&](size_t p) {
            const double phi = shape->signedDistance(xs[p]);
            if (phi < 0.0 || phi >= d.width) return;
            const double s = 1.0 - phi / d.width; // 1 at the FAB surface, 0 at the zone's edge
            const double profile = d.profile == DampingProfile::Linear      ? s
                                   : d.profile == DampingProfile::Quadratic ? s * s
                                                                            : s * s * (3.0 - 2.0 * s);
            const double blend = 1.0 - std::exp(-d.strength * profile * dt);
            vs[p] += (fab.materialVelocity(xs[p], t) - vs[p]) * blend;
        }, 4096);
    }
}

} // namespace fabsim::fab
