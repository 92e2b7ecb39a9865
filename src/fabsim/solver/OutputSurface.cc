/// @brief The liquid surface written to outputs: the solver's particle surface at a finer voxel.
///
/// Outputs used to rasterise particles as spheres and erode them (OpenVDB), a second surface
/// definition that sat a quarter cell below the water, lost 13% of the dam break's volume over
/// 40 frames and left out the FAB material. Here the Zhu-Bridson distance of the step
/// (LiquidSurface.h) is evaluated at dx / refinement in the cells near its zero level, united
/// with the FAB material (SS17 Sec. 7.2: "particles were meshed ... and unioned with the FAB
/// volume"), and capped by the domain box so that meshes close at the walls. The band also
/// carries the grid velocity at each voxel (the `vel` grid, for motion blur): projected in the
/// liquid, extrapolated into the air the band reaches (>= 3 cells, the band is 1.5), material
/// velocity in FAB cells; past a moving scene's boundary region (MacGrid::boundaryRegion: the
/// faces near its particles), where the grid holds no boundary velocity, the velocity of the
/// boundary that holds the voxel (solids first), else the nearest FAB's material velocity.
#include "fabsim/solver/Simulation.h"

#include "fabsim/core/Parallel.h"

#include <cmath>
#include <limits>

namespace fabsim {

namespace {

/// Signed distance to the box (negative inside).
double boxDistance(const Aabb& box, const Vec3d& x)
{
    Vec3d outside(0.0);
    double inside = -1e300;
    for (int a = 0; a < 3; ++a) {
        const double d = std::max(box.min[a] - x[a], x[a] - box.max[a]);
        outside[a] = std::max(d, 0.0);
        inside = std::max(inside, d);
    }
    return inside > 0.0 ? length(outside) : inside;
}

} // namespace

Simulation::SurfaceBand Simulation::outputSurface(int refinement, const SurfaceDetail* detail) const
{
    const GridSpec& spec = mParams.grid;
    const Vec3i res = spec.resolution;
    const double dx = spec.dx, band = 1.5 * dx;
    const bool withFabs = !mFabs.empty();
    const std::vector<fab::BoundaryPtr> shapes = fab::fabShapesAt(mFabs, mTime);
    // The FAB material's distance at x and, with `owner`, the FAB whose velocity x takes past
    // the boundary's region: the boundary's owner rule (Boundary.cc), the first FAB that holds
    // x, else the nearest.
    const auto fabDistance = [&](const Vec3d& x, uint16_t* owner = nullptr) {
        double d = 1e30, closest = std::numeric_limits<double>::infinity();
        bool held = false;
        if (owner) *owner = 0;
        for (size_t f = 0; f < shapes.size(); ++f) {
            const double df = shapes[f]->signedDistance(x);
            d = std::min(d, df);
            if (!owner || held) continue;
            if (df < 0.0) {
                *owner = uint16_t(f);
                held = true;
            } else if (df < closest) {
                closest = df;
                *owner = uint16_t(f);
            }
        }
        return d;
    };
    // Cells near a zero level (of the particle surface, or of the FAB material), one cell more
    // all round (walls included: the cap closes the surface there), and as many more as the
    // detail's offsets reach (its zero is within that of the undisplaced one).
    const int reach = 1 + (detail ? int(std::ceil(detail->bound() / dx)) : 0);
    const Vec3i padded = res + Vec3i(2);
    Array3<uint8_t> close(padded, 0), near(padded, 0);
    parallelForLayers(res[2], [&](int k) {
        for (int j = 0; j < res[1]; ++j)
            for (int i = 0; i < res[0]; ++i) {
                bool c = std::abs(mParticlePhi(i, j, k)) < band;
                if (!c && withFabs) c = std::abs(fabDistance(spec.cellCenter(i, j, k))) < band;
                close(i + 1, j + 1, k + 1) = c;
            }
    });
    for (int pass = 0; pass < reach; ++pass) {
        if (pass > 0) std::swap(close, near);
        parallelForLayers(padded[2], [&](int k) {
            for (int j = 0; j < padded[1]; ++j)
                for (int i = 0; i < padded[0]; ++i) {
                    uint8_t any = 0;
                    for (int c = 0; c < 27 && !any; ++c) {
                        const int a = i + c % 3 - 1, b = j + (c / 3) % 3 - 1, d = k + c / 9 - 1;
                        any = close.inBounds(a, b, d) && close(a, b, d);
                    }
                    near(i, j, k) = any;
                }
        });
    }
    SurfaceBand out;
    out.voxelSize = dx / refinement;
    out.origin = spec.origin + Vec3d(0.5 * out.voxelSize);
    std::vector<uint32_t> nearCells;
    for (size_t c = 0; c < near.count(); ++c)
        if (near[c]) nearCells.push_back(uint32_t(c));
    const int perCell = refinement * refinement * refinement;
    out.voxels.resize(nearCells.size() * perCell);
    std::vector<Vec3d> points(out.voxels.size());
    parallelFor(0, nearCells.size(), [&](size_t n) {
        const Vec3i cell = near.coordinates(nearCells[n]) - Vec3i(1);
        for (int s = 0; s < perCell; ++s) {
            const Vec3i v = cell * refinement + Vec3i(s % refinement, (s / refinement) % refinement, s / (refinement * refinement));
            out.voxels[n * perCell + s] = v;
            points[n * perCell + s] = out.origin + Vec3d(v[0], v[1], v[2]) * out.voxelSize;
        }
    }, 256);
    const Particles& particles = withFabs ? mSurfaceParticles : mParticles;
    const std::vector<uint32_t>& cellStart = withFabs ? mSurfaceCellStart : mCellStart;
    // The curvature correction's moves of the solver's zero level (listed per cell by the
    // last updateSurface), interpolated between cell centres onto the voxels, so that the
    // written surface is the one the solver measures. Only the cells next to the zero moved,
    // so the interpolation weighs those alone (a voxel between a moved cell and one farther
    // out takes the moved one's shift, not a fraction of it). The solver moved a distance; the
    // voxels sample the kernel function, whose slope at its zero is the flat surface's (0.61
    // at R = 2), so they move by the shift times that slope.
    Array3<float> shift;
    const double slope = surface::kernelCurvature(mParams.surface.kernelRadius, mParams.surface.particleRadius).slope;
    if (!mSurfaceShifts.empty()) {
        shift.resize(res, std::numeric_limits<float>::quiet_NaN()); // NaN: not moved
        for (const surface::SurfaceShift& s : mSurfaceShifts) shift[s.cell] = float(s.shift * slope);
    }
    const auto shiftAt = [&](const Vec3d& x) {
        const Vec3d g = spec.worldToIndex(x) - Vec3d(0.5);
        int base[3];
        double f[3];
        for (int a = 0; a < 3; ++a) {
            base[a] = int(std::floor(g[a]));
            f[a] = g[a] - base[a];
        }
        double sum = 0, weight = 0;
        for (int c = 0; c < 8; ++c) {
            const int i = base[0] + (c & 1), j = base[1] + ((c >> 1) & 1), k = base[2] + (c >> 2);
            if (!shift.inBounds(i, j, k) || std::isnan(shift(i, j, k))) continue;
            const double w = (c & 1 ? f[0] : 1 - f[0]) * (c & 2 ? f[1] : 1 - f[1]) * (c & 4 ? f[2] : 1 - f[2]);
            sum += w * shift(i, j, k);
            weight += w;
        }
        return weight > 0 ? sum / weight : 0.0;
    };
    const auto correct = [&](const std::vector<Vec3d>& at, std::vector<float>& values) {
        if (shift.count() == 0) return;
        parallelFor(0, at.size(), [&](size_t n) { values[n] -= float(shiftAt(at[n])); }, 1024);
    };
    std::vector<float> phi;
    surface::sampleLiquidSdf(particles, cellStart, spec, mParams.surface, points, phi);
    correct(points, phi);
    std::vector<double> fab(withFabs ? points.size() : 0);
    // Past the boundary's region a voxel takes the velocity of its FAB owner (velocityAt below):
    // with one FAB, or a region over the whole grid, no owner is needed.
    const CellBox sampled = mGrid.boundaryRegion().inner(res); // a point's trilinear faces are the region's
    const bool everywhere = !withFabs || sampled.covers(res);
    std::vector<uint16_t> owner(shapes.size() > 1 && !everywhere ? points.size() : 0, 0);
    const auto ownerOf = [&](size_t n) { return owner.empty() ? nullptr : &owner[n]; };
    if (withFabs) parallelFor(0, points.size(), [&](size_t n) { fab[n] = fabDistance(points[n], ownerOf(n)); }, 256);
    // With detail, the fields are sampled again where the detail moves a point from, for the
    // points within its reach (and two voxels) of a zero level: the others keep their sign and
    // a value within `bound` of the distance, and the detail (an ocean inversion per point)
    // is not paid for them.
    std::vector<size_t> moved;
    std::vector<Vec3d> detailVelocity(detail ? points.size() : 0, Vec3d(0.0));
    if (detail) {
        const double reachOfDetail = detail->bound() + 2.0 * out.voxelSize;
        for (size_t n = 0; n < points.size(); ++n)
            if (std::abs(phi[n]) < reachOfDetail || (withFabs && std::abs(fab[n]) < reachOfDetail)) moved.push_back(n);
        std::vector<Vec3d> from(moved.size()), offsets(moved.size()), velocities(moved.size());
        constexpr size_t kBatch = 256;
        parallelFor(0, (moved.size() + kBatch - 1) / kBatch, [&](size_t b) {
            const size_t first = b * kBatch, count = std::min(kBatch, moved.size() - first);
            for (size_t m = first; m < first + count; ++m) from[m] = points[moved[m]];
            detail->sample({from.data() + first, count}, mTime, {offsets.data() + first, count}, {velocities.data() + first, count});
            for (size_t m = first; m < first + count; ++m) {
                from[m] -= offsets[m];
                detailVelocity[moved[m]] = velocities[m];
                if (withFabs) fab[moved[m]] = fabDistance(from[m], ownerOf(moved[m]));
            }
        }, 1);
        std::vector<float> movedPhi; // `moved` keeps the points' order, so a cell's points stay together
        surface::sampleLiquidSdf(particles, cellStart, spec, mParams.surface, from, movedPhi);
        correct(from, movedPhi);
        for (size_t m = 0; m < moved.size(); ++m) {
            phi[moved[m]] = movedPhi[m];
            points[moved[m]] = from[m]; // where the velocity is sampled below
        }
    }
    const Aabb domain{spec.origin, spec.maxCorner()};
    out.united.resize(points.size());
    out.velocity.resize(points.size());
    if (withFabs) {
        out.simulated.resize(points.size());
        out.fab.resize(points.size());
    }
    const BoundaryList solids = everywhere ? BoundaryList() : solidsAt(mTime);
    const auto velocityAt = [&](size_t n) {
        const Vec3d& x = points[n];
        if (everywhere) return mGrid.sampleVelocity(x);
        if (const Vec3i c = spec.cellOf(x); sampled.contains(c[0], c[1], c[2])) return mGrid.sampleVelocity(x);
        // The boundary's owner rule (Boundary.cc): the first solid, then FAB, that holds x, else
        // the nearest FAB (found with the FABs' distance above).
        for (const auto& solid : solids)
            if (solid->sideOf(x) < 0.0) return solid->velocity(x);
        const size_t f = owner.empty() ? 0 : owner[n];
        const fab::Fab& fab = mFabs[f];
        return fab.material ? fab.material->velocity(x, mTime) : shapes[f]->velocity(x);
    };
    parallelFor(0, points.size(), [&](size_t n) {
        const Vec3d v = velocityAt(n) + (detail ? detailVelocity[n] : Vec3d(0.0));
        out.velocity[n] = Vec3f(float(v[0]), float(v[1]), float(v[2]));
        // The cap stays on the walls: at the voxel, not where the detail moved it from.
        const Vec3i& vox = out.voxels[n];
        const double wall = boxDistance(domain, out.origin + Vec3d(vox[0], vox[1], vox[2]) * out.voxelSize);
        if (!withFabs) {
            out.united[n] = float(std::max(double(phi[n]), wall));
            return;
        }
        const double f = fab[n];
        out.united[n] = float(std::max(std::min(double(phi[n]), f), wall));
        out.simulated[n] = float(std::max({double(phi[n]), -f, wall}));
        out.fab[n] = float(std::max(f, wall));
    }, 1024);
    return out;
}

void Simulation::particleVorticity(std::vector<float>& out) const
{
    const Particles::PositionView xs = mParticles.positions();
    out.resize(xs.size());
    const GridSpec& spec = mParams.grid;
    const double h = 0.5 * spec.dx;
    const FaceField& u = mGrid.velocity();
    parallelFor(0, xs.size(), [&](size_t p) {
        // d(component c)/d(axis a), central over [x - h e_a, x + h e_a].
        const auto derivative = [&](int c, int a) {
            Vec3d lo = xs[p], hi = xs[p];
            lo[a] -= h;
            hi[a] += h;
            return (MacGrid::sampleComponent(spec, u[c], c, hi) - MacGrid::sampleComponent(spec, u[c], c, lo)) / (2.0 * h);
        };
        const Vec3d curl(derivative(2, 1) - derivative(1, 2), derivative(0, 2) - derivative(2, 0),
                         derivative(1, 0) - derivative(0, 1));
        out[p] = float(length(curl));
    }, 4096);
}

} // namespace fabsim
