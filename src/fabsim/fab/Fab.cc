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

double Fab::maxShapeSpeed(double t0, double t1, const Aabb& region) const { return shape->maxSpeed(t0, t1, region); }

double Fab::maxMaterialSpeed(double t0, double t1, const Aabb& region) const
{
    if (!material) return maxShapeSpeed(t0, t1, region);
    const Aabb box = shape->at(t0)->bounds().united(shape->at(t1)->bounds()).intersected(region);
    if (box.isEmpty()) return 0.0;
    return std::max(material->maxSpeed(box, t0), material->maxSpeed(box, t1));
}

std::vector<BoundaryPtr> fabShapesAt(const std::vector<Fab>& fabs, double t)
{
    std::vector<BoundaryPtr> shapes;
    for (const Fab& f : fabs) shapes.push_back(f.shape->at(t));
    return shapes;
}

int containingFab(const std::vector<BoundaryPtr>& shapes, const Vec3d& x)
{
    for (size_t f = 0; f < shapes.size(); ++f)
        if (shapes[f]->signedDistance(x) < 0.0) return int(f);
    return -1;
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
    const std::vector<BoundaryPtr> shapes = fabShapesAt(fabs, t);
    for (size_t fi = 0; fi < fabs.size(); ++fi) {
        const BoundaryPtr& shape = shapes[fi];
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
                        // Material in an overlap belongs to the first FAB: one ghost, not two.
                        if (d < 0.0 && d >= -depth && containingFab(shapes, x) == int(fi))
                            layers[size_t(k - lo[2])].push_back(x);
                    });
                }
        });
        for (const auto& l : layers)
            for (const Vec3d& x : l) particles.append(x, Vec3d(0.0));
    }
}

namespace {

struct Candidate {
    Vec3d x, v;
    Mat3d c;
    uint32_t fab;
};

} // namespace

MaterialSetReport updateMaterialSet(Particles& particles, const std::vector<Fab>& fabs, const std::optional<Aabb>& killBox,
                                    const GridSpec& spec, const BoundaryList& solids, const SeedingSettings& seeding,
                                    double t, double dt)
{
    MaterialSetReport report;
    report.perFab.resize(fabs.size());
    if (fabs.empty() && !killBox) return report;
    const double t1 = t + dt;
    const std::vector<BoundaryPtr> before = fabShapesAt(fabs, t), after = fabShapesAt(fabs, t1);

    // 1. Deletion: particles that end inside a FAB, or outside the kill box. The FAB distance is
    // first taken once per occupied cell, at its centre: a cell whose centre is more than a cell
    // outside every FAB holds no point inside one (distances are 1-Lipschitz), so only particles
    // near a FAB pay for the exact test (wave shapes invert a map per query).
    const std::vector<Vec3d>& xs = particles.position();
    std::vector<uint8_t> remove(xs.size(), 0);
    std::vector<int32_t> owner(xs.size(), -1);
    const Aabb domain{spec.origin, spec.maxCorner()};
    const Vec3i res = spec.resolution;
    const auto cellIndex = [&](const Vec3d& x) {
        const Vec3i c = spec.cellOf(x);
        return size_t(c[0]) + size_t(res[0]) * (size_t(c[1]) + size_t(res[1]) * size_t(c[2]));
    };
    const size_t cells = size_t(res[0]) * size_t(res[1]) * size_t(res[2]);
    std::vector<uint8_t> nearFab(cells, 0); // 3 occupied, then 1 far from every FAB or 2 near one
    parallelFor(0, xs.size(), [&](size_t p) { if (domain.contains(xs[p])) nearFab[cellIndex(xs[p])] = 3; }, 4096);
    parallelFor(0, nearFab.size(), [&](size_t c) {
        if (nearFab[c] != 3) return;
        const Vec3i ijk(int(c % size_t(res[0])), int((c / size_t(res[0])) % size_t(res[1])), int(c / (size_t(res[0]) * res[1])));
        const Vec3d centre = spec.cellCenter(ijk[0], ijk[1], ijk[2]);
        bool near = false;
        for (const BoundaryPtr& shape : after) near = near || shape->signedDistance(centre) < spec.dx;
        nearFab[c] = near ? 2 : 1;
    }, 1024);
    parallelFor(0, xs.size(), [&](size_t p) {
        if (killBox && !killBox->contains(xs[p])) {
            remove[p] = 1;
            return;
        }
        if (domain.contains(xs[p]) && nearFab[cellIndex(xs[p])] == 1) return;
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
    // Each candidate is seeded by the FAB that owns it (the first containing it). Candidates just
    // outside every FAB, in the air, are followed in sub-steps: material that enters a FAB and
    // leaves it within the step (past a convex corner or a curved silhouette) is that FAB's
    // material when it leaves, and the flux through the outflow face includes it.
    const Aabb visible = domain.expanded(spec.dx);
    const double h = 0.25 * spec.dx;
    const int subs = std::max(1, seeding.fluxSubsteps);
    const double subDt = dt / subs;
    std::vector<std::vector<BoundaryPtr>> between(size_t(subs - 1)); // shapes at t + k dt / subs
    for (int k = 1; k < subs; ++k)
        for (const Fab& f : fabs) between[size_t(k - 1)].push_back(f.shape->sampleAt(t + k * subDt));
    const Array3<double>* phi = seeding.liquidPhi;
    const auto isAir = [&](const Vec3d& x) { return phi && phi->sampleLinear(spec.worldToIndex(x) - Vec3d(0.5)) > 0.0; };
    for (size_t fi = 0; fi < fabs.size(); ++fi) {
        const Fab& fab = fabs[fi];
        const BoundaryField& shape0 = *before[fi];
        // How far material can move relative to the surface in dt: the speeds over the whole step
        // (a step that starts at a key sees the motion it enters) on the part of the FAB in view.
        const double relative = (fab.maxMaterialSpeed(t, t1, visible) + fab.maxShapeSpeed(t, t1, visible)) * dt;
        const double band = relative + fab.bandMargin * spec.dx;
        const Aabb region = shape0.bounds().expanded(band).intersected(domain);
        if (region.isEmpty()) continue;
        Vec3i lo, hi;
        spec.cellRange(region, lo, hi);
        // A cell whose centre is farther than this from the surface holds no band point.
        const double reach = band + 0.87 * spec.dx;
        const double stratum = stratumSpacing(spec.dx, seeding.particlesPerCell);
        std::vector<std::vector<Candidate>> layers(size_t(std::max(0, hi[2] - lo[2])));
        std::vector<size_t> temporaries(layers.size(), 0);
        tbb::parallel_for(lo[2], hi[2], [&](int k) {
            std::vector<Candidate>& out = layers[size_t(k - lo[2])];
            for (int j = lo[1]; j < hi[1]; ++j)
                for (int i = lo[0]; i < hi[0]; ++i) {
                    const Vec3d centre = spec.cellCenter(i, j, k);
                    const double dc = shape0.signedDistance(centre);
                    if (std::abs(dc) > reach) continue;
                    // Candidates sit on the stratum lattice carried by the material displacement,
                    // so that each lattice point of material crosses the FAB surface once (no
                    // aliasing with the flux, no sampling noise), and unjittered, so that the
                    // particle surface the ghost-fluid pressure follows stays flat.
                    const Vec3d moved = fab.materialDisplacement(centre, t);
                    Vec3d shift;
                    for (int a = 0; a < 3; ++a) shift[a] = moved[a] - stratum * std::floor(moved[a] / stratum);
                    const auto candidate = [&](const Vec3d& x0) {
                        const double d0 = shape0.signedDistance(x0);
                        const bool inside = d0 < 0.0;
                        if (inside ? d0 < -band : (subs == 1 || d0 >= relative)) return;
                        // The first FAB containing x0: this one (known from d0) unless an earlier one does.
                        int owner = -1;
                        for (size_t g = 0; g < before.size(); ++g) {
                            if (g == fi) {
                                if (!inside) continue;
                                owner = int(fi);
                                break;
                            }
                            if (before[g]->signedDistance(x0) < 0.0) {
                                owner = int(g);
                                break;
                            }
                        }
                        if (inside ? owner != int(fi) : owner >= 0 || !isAir(x0)) return;
                        ++temporaries[size_t(k - lo[2])];
                        Vec3d x1 = x0;
                        if (inside) { // midpoint rule in time through the material velocity
                            const Vec3d mid = x0 + fab.materialVelocity(x0, t) * (0.5 * dt);
                            x1 = x0 + fab.materialVelocity(mid, t + 0.5 * dt) * dt;
                        } else { // the same in sub-steps, noting the first FAB entered
                            int entered = -1;
                            for (int sub = 0; sub < subs; ++sub) {
                                const double ts = t + sub * subDt;
                                const Vec3d mid = x1 + fab.materialVelocity(x1, ts) * (0.5 * subDt);
                                x1 += fab.materialVelocity(mid, ts + 0.5 * subDt) * subDt;
                                if (sub + 1 < subs && entered < 0) entered = containingFab(between[size_t(sub)], x1);
                            }
                            if (entered != int(fi)) return;
                        }
                        if (!domain.contains(x1) || (killBox && !killBox->contains(x1))) return;
                        if (containingFab(after, x1) >= 0) return;
                        for (const auto& s : solids)
                            if (s->signedDistance(x1) <= 0.0) return;
                        Candidate c{x1, fab.materialVelocity(x1, t1), Mat3d(), uint32_t(fi)};
                        if (seeding.withAffine) c.c = fab.materialGradient(x1, t1, h);
                        out.push_back(c);
                    };
                    forEachLatticePoint(spec, {i, j, k}, seeding.particlesPerCell, shift, candidate);
                }
        });
        for (size_t l = 0; l < layers.size(); ++l) {
            report.temporary += temporaries[l];
            for (const Candidate& c : layers[l]) particles.append(c.x, c.v, c.c, {t1, int32_t(fi)});
            report.perFab[fi].seeded += layers[l].size();
        }
    }
    return report;
}

void applyDamping(Particles& particles, const std::vector<Fab>& fabs, const GridSpec& spec, double t, double dt)
{
    std::vector<BoundaryPtr> shapes;
    std::vector<size_t> damped; // FABs with a damping zone, in order
    for (size_t f = 0; f < fabs.size(); ++f) {
        const Damping& d = fabs[f].damping;
        if (d.width <= 0.0 || d.strength <= 0.0) continue;
        shapes.push_back(fabs[f].shape->at(t));
        damped.push_back(f);
    }
    if (damped.empty()) return;
    const double h = 0.25 * spec.dx;
    std::vector<Vec3d>& xs = particles.position();
    std::vector<Vec3d>& vs = particles.velocity();
    const bool affine = particles.hasAffine();
    parallelFor(0, xs.size(), [&](size_t p) {
        for (size_t z = 0; z < damped.size(); ++z) {
            const Fab& fab = fabs[damped[z]];
            const Damping& d = fab.damping;
            const double phi = shapes[z]->signedDistance(xs[p]);
            if (phi < 0.0 || phi >= d.width) continue;
            const double s = 1.0 - phi / d.width; // 1 at the FAB surface, 0 at the zone's edge
            const double profile = d.profile == DampingProfile::Linear      ? s
                                   : d.profile == DampingProfile::Quadratic ? s * s
                                                                            : s * s * (3.0 - 2.0 * s);
            // Exact decay of dv/dt = -strength profile (v - m) over dt, for any dt.
            const double blend = 1.0 - std::exp(-d.strength * profile * dt);
            vs[p] += (fab.materialVelocity(xs[p], t) - vs[p]) * blend;
            if (affine) {
                Mat3d& c = particles.affine()[p];
                const Mat3d g = fab.materialGradient(xs[p], t, h);
                for (int r = 0; r < 3; ++r)
                    for (int col = 0; col < 3; ++col) c.m[r][col] += (g.m[r][col] - c.m[r][col]) * blend;
            }
            return; // the first FAB whose zone holds the particle
        }
    }, 4096);
}

} // namespace fabsim::fab
