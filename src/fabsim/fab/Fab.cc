/// @brief FAB boundary fields, the liquid union, the material set update and damping [SS17 Sec. 4].
#include "fabsim/fab/Fab.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/core/Strata.h"

#include <array>
#include <atomic>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

namespace fabsim::fab {

namespace {
/// Cells (of dx) outside a FAB within which a cell may hold a point inside it: the cell's half
/// diagonal, 0.87 dx, at the band's Lipschitz bound. The seeding from a material's own lattice
/// (FabShape::leavingMaterial) visits no cell farther out.
constexpr double kLabelSeedingReach = FabBand::kLipschitz * 0.87;
} // namespace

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

void Fab::sampleMaterial(std::span<const Vec3d> xs, double t, std::span<Vec3d> velocities, std::span<Mat3d> gradients,
                         double h) const
{
    if (material) {
        material->sample(xs, t, velocities, gradients, h);
        return;
    }
    for (size_t n = 0; n < xs.size(); ++n) velocities[n] = shape->velocity(xs[n], t);
    if (!gradients.empty())
        for (size_t n = 0; n < xs.size(); ++n) gradients[n] = shape->velocityGradient(xs[n], t, h);
}

bool Fab::isStatic() const { return shape->isStatic() && (!material || material->isSteady()); }

double Fab::maxShapeSpeed(double t0, double t1, const Aabb& region) const { return shape->maxSpeed(t0, t1, region); }

double Fab::maxRelativeSpeed(double t0, double t1, const Aabb& region) const
{
    if (!material) return 0.0;
    const double own = shape->maxSpeedRelativeTo(*material, t0, t1, region);
    return own >= 0.0 ? own : maxMaterialSpeed(t0, t1, region) + maxShapeSpeed(t0, t1, region);
}

SeedingReach seedingReach(const Fab& fab, const GridSpec& spec, int particlesPerCell, double t, double dt)
{
    const Aabb visible = Aabb{spec.origin, spec.maxCorner()}.expanded(spec.dx);
    const double t1 = t + dt;
    SeedingReach r;
    r.relative = fab.maxRelativeSpeed(t, t1, visible) * dt;
    r.band = r.relative + fab.bandMargin * spec.dx;
    r.fromLabels = fab.material && isStratified(particlesPerCell) && fab.shape->seedsFromLabels(*fab.material, t, t1);
    return r;
}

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
        if (shapes[f]->sideOf(x) < 0.0) return int(f);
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

void FabBoundary::velocities(std::span<const Vec3d> xs, std::span<Vec3d> out) const
{
    if (!mFab.material) {
        mShape->velocities(xs, out);
        return;
    }
    mFab.material->sample(xs, mT1, out, {}, 0.0);
    if (mT0 == mT1) return;
    // The values at t0 in chunks on the stack: a call allocates nothing.
    constexpr size_t kChunk = 64;
    std::array<Vec3d, kChunk> early;
    for (size_t begin = 0; begin < xs.size(); begin += kChunk) {
        const size_t n = std::min(kChunk, xs.size() - begin);
        mFab.material->sample(xs.subspan(begin, n), mT0, std::span<Vec3d>(early.data(), n), {}, 0.0);
        for (size_t i = 0; i < n; ++i) out[begin + i] = (early[i] + out[begin + i]) * 0.5;
    }
}

BoundaryList fabBoundaries(const std::vector<Fab>& fabs, double t0, double t1)
{
    BoundaryList list;
    for (const Fab& f : fabs) list.push_back(std::make_shared<FabBoundary>(f, t0, t1));
    return list;
}

namespace {

/// Whether a FAB before `fab` in order contains x (then x is that FAB's material).
bool inEarlierFab(const std::vector<BoundaryPtr>& shapes, size_t fab, const Vec3d& x)
{
    for (size_t g = 0; g < fab; ++g)
        if (shapes[g]->sideOf(x) < 0.0) return true;
    return false;
}

} // namespace

void uniteWithFabs(const FabBands& centres, MacGrid& grid)
{
    if (centres.empty()) return;
    for (const FabBand* band : centres) band->lowerTo(grid.liquidPhi());
}

void appendSurfaceGhosts(Particles& particles, const std::vector<Fab>& fabs, double t, const GridSpec& spec,
                         int particlesPerCell, double depth, const Array3<uint8_t>& wanted, const FabBands& centres)
{
    const std::vector<BoundaryPtr> shapes = fabShapesAt(fabs, t);
    // The farthest a ghost point lies from its cell's centre, times the bands' Lipschitz safety.
    const double reach = FabBand::kLipschitz * stratumReach(spec.dx, particlesPerCell);
    for (size_t fi = 0; fi < fabs.size(); ++fi) {
        const BoundaryPtr& shape = shapes[fi];
        const FabBand& band = *centres[fi];
        const std::vector<Vec3i>& tiles = band.bandTiles();
        std::vector<std::vector<Vec3d>> perTile(tiles.size());
        parallelFor(0, tiles.size(), [&](size_t b) {
            const Vec3i lo = tiles[b], hi = band.tileEnd(lo);
            for (int k = lo[2]; k < hi[2]; ++k)
                for (int j = lo[1]; j < hi[1]; ++j)
                    for (int i = lo[0]; i < hi[0]; ++i) {
                        if (!wanted(i, j, k)) continue;
                        const double dc = band.exactOr(*shape, i, j, k);
                        if (dc > 0.87 * spec.dx || dc < -depth - 0.87 * spec.dx) continue;
                        // A cell whose centre lies deeper than `reach` inside and not within
                        // `reach` of the ghosts' depth holds ghosts at all its points: none is
                        // asked. Not within `reach` of the depth, a point inside is a ghost: only
                        // the side is asked (a wave FAB's costs less than its distance).
                        const bool shallow = dc - reach >= -depth, all = dc + reach < 0.0 && shallow;
                        forEachStratumPoint(spec, {i, j, k}, particlesPerCell, 0, 0.0, Vec3d(0.0), [&](const Vec3d& x) {
                            if (!all && shallow && !(shape->sideOf(x) < 0.0)) return;
                            if (!all && !shallow) {
                                const double d = shape->signedDistance(x);
                                if (!(d < 0.0 && d >= -depth)) return;
                            }
                            // Material in an overlap belongs to the first FAB: one ghost, not two.
                            if (!inEarlierFab(shapes, fi, x)) perTile[b].push_back(x);
                        });
                    }
        }, 1);
        for (const auto& l : perTile)
            for (const Vec3d& x : l) particles.append(x, Vec3d(0.0));
    }
}

namespace {

struct Candidate {
    Vec3d x, v;
    Mat3d c;
};

/// Per-task scratch of the seeding, reused across tiles (no allocation per candidate).
struct SeedScratch {
    std::vector<Vec3d> x0, mid, x1, v; // a tile's candidates
    std::vector<Mat3d> c;
    std::vector<std::pair<Vec3d, Vec3d>> leaving; // a cell's, from FabShape::leavingMaterial
};

} // namespace

MaterialSetReport updateMaterialSet(Particles& particles, const std::vector<Fab>& fabs, const std::optional<Aabb>& killBox,
                                    const GridSpec& spec, const BoundaryList& solids, const SeedingSettings& seeding,
                                    const FabBands& before, const FabBands& after, double t, double dt)
{
    MaterialSetReport report;
    report.perFab.resize(fabs.size());
    if (fabs.empty() && !killBox) return report;
    const double t1 = t + dt;
    const std::vector<BoundaryPtr> shapesBefore = fabShapesAt(fabs, t), shapesAfter = fabShapesAt(fabs, t1);

    // 1. Deletion: particles that end inside a FAB, or outside the kill box. A cell whose centre
    // is more than a cell outside every FAB at t + dt (the band's value there) holds no point
    // inside one (distances are 1-Lipschitz), so only particles near a FAB pay for the exact test
    // (wave shapes invert a map per query).
    const size_t count = particles.size();
    std::vector<uint8_t> remove(count, 0);
    std::vector<int32_t> owner(count, -1);
    const Aabb domain{spec.origin, spec.maxCorner()};
    const auto nearFab = [&](const Vec3i& c) {
        for (const FabBand* band : after)
            if ((*band)(c[0], c[1], c[2]) < spec.dx || !band->exactAt(c[0], c[1], c[2])) return true;
        return false;
    };
    parallelFor(0, count, [&](size_t p) {
        const Vec3d x = particles.position(p);
        if (killBox && !killBox->contains(x)) {
            remove[p] = 1;
            return;
        }
        if (domain.contains(x)) {
            const Vec3i c = spec.cellOf(x);
            if (!nearFab(c)) return;
        }
        owner[p] = containingFab(shapesAfter, x);
        remove[p] = owner[p] >= 0;
    }, 4096);
    for (size_t p = 0; p < count; ++p) {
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
    // material when it leaves, and the flux through the outflow face includes it. Only the tiles
    // of the FAB's band are visited, and the material velocity is asked for a tile's candidates
    // at once (Fab::sampleMaterial).
    const double h = 0.25 * spec.dx;
    const int subs = std::max(1, seeding.fluxSubsteps);
    const double subDt = dt / subs;
    std::vector<std::vector<BoundaryPtr>> between(size_t(subs - 1)); // shapes at t + k dt / subs
    for (int k = 1; k < subs; ++k)
        for (const Fab& f : fabs) between[size_t(k - 1)].push_back(f.shape->sampleAt(t + k * subDt));
    const Array3<double>* phi = seeding.liquidPhi;
    const auto isAir = [&](const Vec3d& x) { return phi && phi->sampleLinear(spec.worldToIndex(x) - Vec3d(0.5)) > 0.0; };
    tbb::enumerable_thread_specific<SeedScratch> scratch;
    for (size_t fi = 0; fi < fabs.size(); ++fi) {
        const Fab& fab = fabs[fi];
        const BoundaryField& shape0 = *shapesBefore[fi];
        const FabBand& band0 = *before[fi];
        const SeedingReach reach = seedingReach(fab, spec, seeding.particlesPerCell, t, dt);
        // Material that moves with its shape (no relative speed over the step: a kinematic
        // solid [SS17 Fig. 6], or a wave window at rest in label space, whose shape rides its
        // own ocean) never leaves it, so it has nothing to seed. The band's temporaries would
        // all end inside again: 48,645 per step in the JONSWAP window, 61% of its step.
        if (reach.relative <= 0.0) continue;
        // A cell whose centre is farther than this from the surface holds no band point.
        const double cellReach = reach.band + 0.87 * spec.dx;
        if (!band0.width().holds({cellReach, reach.fromLabels ? kLabelSeedingReach * spec.dx : cellReach}))
            throw InternalError("updateMaterialSet: the FAB band at t is narrower than the seeding band");
        const double stratum = stratumSpacing(spec.dx, seeding.particlesPerCell);
        const bool stratified = isStratified(seeding.particlesPerCell);
        const std::vector<Vec3i>& tiles = band0.bandTiles();
        std::vector<std::vector<Candidate>> perTile(tiles.size());
        std::vector<size_t> temporaries(tiles.size(), 0);
        // The first FAB containing x0 when this one does (d0 < 0) or does not.
        const auto ownerOf = [&](const Vec3d& x0, bool inside) {
            for (size_t g = 0; g < shapesBefore.size(); ++g) {
                if (g == fi) {
                    if (inside) return int(fi);
                    continue;
                }
                if (shapesBefore[g]->sideOf(x0) < 0.0) return int(g);
            }
            return -1;
        };
        const auto keep = [&](const Vec3d& x1) {
            if (!domain.contains(x1) || (killBox && !killBox->contains(x1))) return false;
            if (containingFab(shapesAfter, x1) >= 0) return false;
            for (const auto& s : solids)
                if (s->sideOf(x1) <= 0.0) return false;
            return true;
        };
        // A tile whose material cannot leave the shape has nothing to seed: where the surface
        // slides along itself (a lake window's lake away from the window), its candidates
        // would all end inside again. The ball of a tile holds the box its candidates occupy:
        // its cells, and for a particle count that is not a cube, the cell's points shifted by
        // up to a stratum (forEachLatticePoint). Asked in chunks of tiles.
        std::vector<uint8_t> kept(tiles.size(), 0);
        if (fab.material) {
            std::vector<FabShape::Ball> balls(tiles.size());
            for (size_t b = 0; b < tiles.size(); ++b) {
                const Vec3i lo = tiles[b], hi = band0.tileEnd(lo);
                const Vec3d first = spec.origin + Vec3d(lo[0], lo[1], lo[2]) * spec.dx;
                const Vec3d last = spec.origin + Vec3d(hi[0], hi[1], hi[2]) * spec.dx + Vec3d(stratified ? 0.0 : stratum);
                balls[b] = {0.5 * (first + last), 0.5 * length(last - first)};
            }
            constexpr size_t kChunk = 64;
            parallelFor(0, (tiles.size() + kChunk - 1) / kChunk, [&](size_t c) {
                const size_t begin = c * kChunk, n = std::min(kChunk, tiles.size() - begin);
                fab.shape->keepsMaterialNear(*fab.material, std::span<const FabShape::Ball>(balls).subspan(begin, n), t, t1,
                                             std::span<uint8_t>(kept).subspan(begin, n));
            }, 1);
        }
        parallelFor(0, tiles.size(), [&](size_t b) {
            if (kept[b]) return;
            SeedScratch& w = scratch.local();
            w.x0.clear();
            w.x1.clear();
            const Vec3i lo = tiles[b], hi = band0.tileEnd(lo);
            for (int k = lo[2]; k < hi[2]; ++k)
                for (int j = lo[1]; j < hi[1]; ++j)
                    for (int i = lo[0]; i < hi[0]; ++i) {
                        // Far from the water the band may be coarse: the shape's own distance.
                        const double dc = band0.exactOr(shape0, i, j, k);
                        if (std::abs(dc) > cellReach) continue;
                        // A shape that knows where its material is seeds the cell itself: the
                        // leaving points of a lattice its material carries exactly.
                        // Inside at t and outside at t + dt are decided as for every candidate
                        // (this FAB at t, `keep` at t + dt), with the deletion's lattices.
                        if (fab.material && stratified) {
                            // No point of a cell whose centre is this far out is inside.
                            if (dc > kLabelSeedingReach * spec.dx) continue;
                            w.leaving.clear();
                            if (fab.shape->leavingMaterial(*fab.material, spec, {i, j, k}, stratum, t, t1, w.leaving)) {
                                for (const auto& [x0, x1] : w.leaving) {
                                    if (!(shape0.sideOf(x0) < 0.0) || ownerOf(x0, true) != int(fi)) continue;
                                    ++temporaries[b];
                                    w.x1.push_back(x1);
                                }
                                continue;
                            }
                        }
                        // Candidates sit on the stratum lattice carried by the material
                        // displacement, so that each lattice point of material crosses the FAB
                        // surface once (no aliasing with the flux, no sampling noise), and
                        // unjittered, so that the particle surface the ghost-fluid pressure
                        // follows stays flat.
                        const Vec3d moved = fab.materialDisplacement(spec.cellCenter(i, j, k), t);
                        Vec3d shift;
                        for (int a = 0; a < 3; ++a) shift[a] = moved[a] - stratum * std::floor(moved[a] / stratum);
                        forEachLatticePoint(spec, {i, j, k}, seeding.particlesPerCell, shift, [&](const Vec3d& x0) {
                            const double d0 = shape0.signedDistance(x0);
                            const bool inside = d0 < 0.0;
                            if (inside ? d0 < -reach.band : (subs == 1 || d0 >= reach.relative)) return;
                            const int first = ownerOf(x0, inside);
                            if (inside ? first != int(fi) : first >= 0 || !isAir(x0)) return;
                            if (!inside && fab.material && !fab.shape->mayEnter(*fab.material, x0, t, t1)) return;
                            ++temporaries[b];
                            if (inside) {
                                w.x0.push_back(x0);
                                return;
                            }
                            // In the air: sub-steps of the midpoint rule, noting the first FAB entered.
                            Vec3d x1 = x0;
                            int entered = -1;
                            for (int sub = 0; sub < subs; ++sub) {
                                const double ts = t + sub * subDt;
                                const Vec3d mid = x1 + fab.materialVelocity(x1, ts) * (0.5 * subDt);
                                x1 += fab.materialVelocity(mid, ts + 0.5 * subDt) * subDt;
                                if (sub + 1 < subs && entered < 0) entered = containingFab(between[size_t(sub)], x1);
                            }
                            if (entered == int(fi)) w.x1.push_back(x1);
                        });
                    }
            // Candidates inside: the midpoint rule in time through the material velocity, a tile at a time.
            const size_t inside = w.x0.size();
            w.v.resize(inside);
            fab.sampleMaterial(w.x0, t, w.v, {}, h);
            w.mid.resize(inside);
            for (size_t n = 0; n < inside; ++n) w.mid[n] = w.x0[n] + w.v[n] * (0.5 * dt);
            fab.sampleMaterial(w.mid, t + 0.5 * dt, w.v, {}, h);
            for (size_t n = 0; n < inside; ++n) w.x1.push_back(w.x0[n] + w.v[n] * dt);
            // Kept where they end outside every FAB; velocity (and C) of the material there.
            size_t kept = 0;
            for (size_t n = 0; n < w.x1.size(); ++n)
                if (keep(w.x1[n])) w.x1[kept++] = w.x1[n];
            w.x1.resize(kept);
            w.v.resize(kept);
            w.c.resize(seeding.withAffine ? kept : 0);
            fab.sampleMaterial(w.x1, t1, w.v, w.c, h);
            std::vector<Candidate>& out = perTile[b];
            out.resize(kept);
            for (size_t n = 0; n < kept; ++n) out[n] = {w.x1[n], w.v[n], seeding.withAffine ? w.c[n] : Mat3d()};
        }, 1);
        for (size_t b = 0; b < tiles.size(); ++b) {
            report.temporary += temporaries[b];
            for (const Candidate& c : perTile[b]) particles.append(c.x, c.v, c.c, {t1, int32_t(fi)});
            report.perFab[fi].seeded += perTile[b].size();
        }
    }
    return report;
}

void applyDamping(Particles& particles, const std::vector<Fab>& fabs, const GridSpec& spec, double t, double dt,
                  DampingScratch& scratch, const FabBands* bands)
{
    std::vector<BoundaryPtr> shapes;
    std::vector<size_t> damped; // FABs with a damping zone, in order
    std::vector<const FabBand*> zoneBands; // per damped FAB: its band on the cell centres at t, or null
    for (size_t f = 0; f < fabs.size(); ++f) {
        const Damping& d = fabs[f].damping;
        if (d.width <= 0.0 || d.strength <= 0.0) continue;
        shapes.push_back(fabs[f].shape->at(t));
        damped.push_back(f);
        const FabBand* band = bands && f < bands->size() ? (*bands)[f] : nullptr;
        zoneBands.push_back(band && band->covers(FabBand::Lattice::CellCentres, {0.0, 0.0}, t) ? band : nullptr);
    }
    if (damped.empty() || particles.empty()) return;
    // A cell outside damped FAB z's zone by its band: every corner's distance is at least the
    // centre's bound less the band's Lipschitz reach to a corner, so past the width (or inside
    // the FAB), and the interpolated distance with it (a margin covers the interpolation's
    // rounding). Such a cell's distances are not asked and its particles are not damped by z.
    const double cornerReach = FabBand::kLipschitz * 0.5 * std::sqrt(3.0) * spec.dx, margin = 1e-9 * spec.dx;
    const auto outsideZone = [&](size_t z, const Vec3i& c) {
        const FabBand* band = zoneBands[z];
        if (!band || !band->exactAt(c[0], c[1], c[2])) return false;
        const double b = (*band)(c[0], c[1], c[2]);
        return b - cornerReach >= fabs[damped[z]].damping.width + margin || b + cornerReach < -margin;
    };

    // The distances at the corners of every cell that holds a particle: one query per node
    // instead of one per particle (8 per cell; a wave shape inverts its map per query).
    const Vec3i nodes = spec.nodeResolution();
    Array3<uint8_t>& needed = scratch.needed;
    if (needed.size() != nodes) needed.resize(nodes);
    needed.fill(0);
    const auto inGrid = [&](const Vec3d& x) {
        const Vec3d f = spec.worldToIndex(x);
        return f[0] >= 0.0 && f[1] >= 0.0 && f[2] >= 0.0 && f[0] < spec.resolution[0] && f[1] < spec.resolution[1] &&
               f[2] < spec.resolution[2];
    };
    // Particles are mostly sorted by cell (the sort precedes the density correction's small
    // moves), so a run of them shares one: each run's cell is tested once (exact either way).
    tbb::parallel_for(tbb::blocked_range<size_t>(0, particles.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        Vec3i last(-1);
        for (size_t p = r.begin(); p != r.end(); ++p) {
            const Vec3d x = particles.position(p);
            if (!inGrid(x)) continue;
            const Vec3i c = spec.cellOf(x);
            if (c == last) continue;
            last = c;
            bool anyZone = false;
            for (size_t z = 0; z < damped.size() && !anyZone; ++z) anyZone = !outsideZone(z, c);
            if (!anyZone) continue;
            for (int n = 0; n < 8; ++n)
                std::atomic_ref<uint8_t>(needed(c[0] + (n & 1), c[1] + ((n >> 1) & 1), c[2] + (n >> 2)))
                    .store(1, std::memory_order_relaxed);
        }
    });
    scratch.distance.resize(damped.size());
    for (size_t z = 0; z < damped.size(); ++z) {
        Array3<double>& distance = scratch.distance[z];
        if (distance.size() != nodes) distance.resize(nodes);
        const BoundaryField& shape = *shapes[z];
        parallelForLayers(nodes[2], [&](int k) {
            for (int j = 0; j < nodes[1]; ++j)
                for (int i = 0; i < nodes[0]; ++i)
                    if (needed(i, j, k)) distance(i, j, k) = shape.signedDistance(spec.node(i, j, k));
        });
    }

    // Each particle's zone (the first damped FAB whose zone holds it) and blend, then each
    // zone's material sampled once per block of particles: a span of points in, a span of
    // velocities out (a wave material inverts or interpolates its map per point either way; one
    // call per block instead of a virtual call, a timer and a lattice lookup per particle).
    const double h = 0.25 * spec.dx;
    const bool affine = particles.hasAffine();
    constexpr size_t kBlock = 4096;
    struct Zone {
        std::vector<size_t> particle;
        std::vector<double> blend;
        std::vector<Vec3d> x, m;
        std::vector<Mat3d> g;
    };
    tbb::enumerable_thread_specific<std::vector<Zone>> perThread; // reused across a thread's blocks
    tbb::parallel_for(tbb::blocked_range<size_t>(0, particles.size(), kBlock), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<Zone>& zones = perThread.local();
        zones.resize(damped.size());
        for (Zone& zone : zones) {
            zone.particle.clear();
            zone.blend.clear();
            zone.x.clear();
        }
        // Each zone's `outsideZone` for the last cell seen (a run of sorted particles shares it).
        std::vector<uint8_t> outside(damped.size());
        Vec3i last(-1);
        for (size_t p = r.begin(); p != r.end(); ++p) {
            const Vec3d x = particles.position(p);
            const bool interpolated = inGrid(x);
            const Vec3d at = spec.worldToIndex(x);
            const Vec3i cell = interpolated ? spec.cellOf(x) : Vec3i(0);
            if (interpolated && cell != last) {
                last = cell;
                for (size_t z = 0; z < damped.size(); ++z) outside[z] = outsideZone(z, cell);
            }
            for (size_t z = 0; z < damped.size(); ++z) {
                const Damping& d = fabs[damped[z]].damping;
                if (interpolated && outside[z]) continue;
                const double phi = interpolated ? scratch.distance[z].sampleLinear(at) : shapes[z]->signedDistance(x);
                if (phi < 0.0 || phi >= d.width) continue;
                const double s = 1.0 - phi / d.width; // 1 at the FAB surface, 0 at the zone's edge
                const double profile = d.profile == DampingProfile::Linear      ? s
                                       : d.profile == DampingProfile::Quadratic ? s * s
                                                                                : s * s * (3.0 - 2.0 * s);
                // Exact decay of dv/dt = -strength profile (v - m) over dt, for any dt.
                zones[z].particle.push_back(p);
                zones[z].blend.push_back(1.0 - std::exp(-d.strength * profile * dt));
                zones[z].x.push_back(x);
                break; // the first FAB whose zone holds the particle
            }
        }
        for (size_t z = 0; z < damped.size(); ++z) {
            Zone& zone = zones[z];
            if (zone.particle.empty()) continue;
            zone.m.resize(zone.x.size());
            zone.g.resize(affine ? zone.x.size() : 0);
            fabs[damped[z]].sampleMaterial(zone.x, t, zone.m, zone.g, h);
            for (size_t n = 0; n < zone.particle.size(); ++n) {
                const size_t p = zone.particle[n];
                const double blend = zone.blend[n];
                const Vec3d v = particles.velocity(p);
                particles.setVelocity(p, v + (zone.m[n] - v) * blend);
                if (affine) {
                    Mat3d c = particles.affine(p);
                    for (int row = 0; row < 3; ++row)
                        for (int col = 0; col < 3; ++col) c.m[row][col] += (zone.g[n].m[row][col] - c.m[row][col]) * blend;
                    particles.setAffine(p, c);
                }
            }
        }
    });
}

} // namespace fabsim::fab
