/// @brief Layered velocity extrapolation and free-slip boundary velocities.
#include "fabsim/solver/Extrapolation.h"

#include "fabsim/core/Parallel.h"

#include <cstring>

namespace fabsim::extrapolation {

void extrapolate(Array3<double>& u, Array3<uint8_t>& valid, int layers, const Array3<uint8_t>* allowed,
                 bool linearFirstLayer)
{
    const Vec3i n = u.size();
    const Vec3<size_t> stride = u.strides();
    // valid: 0 unknown, 1 known, kQueued in the next ring (known once it is filled); so a
    // ring reads only faces known before it, and no per-call mask of the grid is needed.
    constexpr uint8_t kQueued = 2;
    const auto canFill = [&](size_t f) { return !valid[f] && (!allowed || (*allowed)[f]); };
    // The face's coordinates c are passed in: `coordinates` costs three integer divisions.
    const auto forEachNeighbour = [&](size_t f, const Vec3i& c, auto&& fn) {
        for (int a = 0; a < 3; ++a) {
            if (c[a] > 0) fn(f - stride[a], a, -1, c[a] - 1);
            if (c[a] + 1 < n[a]) fn(f + stride[a], a, +1, c[a] + 1);
        }
    };

    // The front: fillable faces touching a known one. Found with one scan (a row at a time,
    // its neighbour rows through pointers), then grown ring by ring, so the cost follows the
    // front's area instead of the grid's volume per ring.
    std::vector<std::vector<uint32_t>> perLayer(static_cast<size_t>(n[2]));
    parallelForLayers(n[2], [&](int k) {
        for (int j = 0; j < n[1]; ++j) {
            const size_t row = u.index(0, j, k);
            const uint8_t* v = valid.data() + row;
            const uint8_t* fillable = allowed ? allowed->data() + row : nullptr;
            const uint8_t* yLo = j > 0 ? v - stride[1] : nullptr;
            const uint8_t* yHi = j + 1 < n[1] ? v + stride[1] : nullptr;
            const uint8_t* zLo = k > 0 ? v - stride[2] : nullptr;
            const uint8_t* zHi = k + 1 < n[2] ? v + stride[2] : nullptr;
            // Eight faces at a time where none of them has a known neighbour (most of a grid
            // away from the liquid): valid holds 0 or 1 here, so the bytes' OR is their any.
            const auto word = [](const uint8_t* p) {
                uint64_t w;
                std::memcpy(&w, p, sizeof w);
                return w;
            };
            for (int i = 0; i < n[0]; ++i) {
                if (i > 0 && i + 9 <= n[0]) {
                    uint64_t near = word(v + i - 1) | word(v + i + 1);
                    if (yLo) near |= word(yLo + i);
                    if (yHi) near |= word(yHi + i);
                    if (zLo) near |= word(zLo + i);
                    if (zHi) near |= word(zHi + i);
                    if (near == 0) {
                        i += 7;
                        continue;
                    }
                }
                if (v[i] || (fillable && !fillable[i])) continue;
                const bool touches = (i > 0 && v[i - 1]) || (i + 1 < n[0] && v[i + 1]) || (yLo && yLo[i]) ||
                                     (yHi && yHi[i]) || (zLo && zLo[i]) || (zHi && zHi[i]);
                if (touches) perLayer[size_t(k)].push_back(uint32_t(row + size_t(i)));
            }
        }
    });
    std::vector<uint32_t> front;
    for (const auto& l : perLayer) front.insert(front.end(), l.begin(), l.end());
    std::vector<double> values;
    for (int layer = 0; layer < layers && !front.empty(); ++layer) {
        values.assign(front.size(), 0.0);
        // Jacobi: every front face reads only faces known before this ring.
        parallelFor(0, front.size(), [&](size_t q) {
            const size_t f = front[q];
            double sum = 0;
            int count = 0;
            forEachNeighbour(f, u.coordinates(f), [&](size_t nb, int a, int d, int cNb) {
                if (valid[nb] != 1) return;
                const int c2 = cNb + d;
                const size_t nb2 = d > 0 ? nb + stride[a] : nb - stride[a];
                const bool linear = linearFirstLayer && layer == 0 && c2 >= 0 && c2 < n[a] && valid[nb2] == 1;
                sum += linear ? 2.0 * u[nb] - u[nb2] : u[nb];
                ++count;
            });
            values[q] = count > 0 ? sum / count : 0.0;
        }, 1024);
        for (size_t q = 0; q < front.size(); ++q) {
            u[front[q]] = values[q];
            valid[front[q]] = 1;
        }
        if (layer + 1 == layers) break;
        std::vector<uint32_t> next;
        for (const uint32_t f : front)
            forEachNeighbour(f, u.coordinates(f), [&](size_t nb, int, int, int) {
                if (!canFill(nb)) return; // known, queued, or not allowed
                valid[nb] = kQueued;
                next.push_back(uint32_t(nb));
            });
        front.swap(next);
    }
}

void extrapolateVelocity(MacGrid& grid, int layers, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Extrapolation);
    for (int axis = 0; axis < 3; ++axis) extrapolate(grid.velocity()[axis], grid.valid()[axis], layers);
}

void applyBoundaryVelocity(MacGrid& grid, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Extrapolation);
    const GridSpec& spec = grid.spec();
    const Array3<double>& solidPhi = grid.solidPhi();
    const auto phiAt = [&](const Vec3d& x) { return solidPhi.sampleLinear(spec.worldToIndex(x)); };
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = grid.velocity()[axis];
        const Array3<float>& open = grid.openFraction()[axis];
        const auto ub = [&](int i, int j, int k) { return grid.boundaryVelocityAt(axis, i, j, k); };
        // The faces whose boundary data are current (beyond, no stage reads u: the written `vel`
        // grid takes a FAB's material velocity there, OutputSurface.cc).
        const CellBox faces = grid.boundaryRegion().faces(axis);
        const Array3<uint8_t>& prescribed = grid.prescribed()[axis];
        parallelForLayers(faces.lo[2], faces.hi[2], [&](int k) {
            for (int j = faces.lo[1]; j < faces.hi[1]; ++j) {
                // A row through pointers; the faces a FAB closes take its velocity at once.
                const size_t row = u.index(0, j, k);
                const float* openRow = open.data() + row;
                const uint8_t* prescribedRow = prescribed.data() + row;
                double* uRow = u.data() + row;
                for (int i = faces.lo[0]; i < faces.hi[0]; ++i) {
                    if (openRow[i] > 0.0f) continue;
                    const Vec3i f(i, j, k);
                    if (f[axis] == 0 || f[axis] == spec.resolution[axis]) {
                        uRow[i] = 0.0;
                        continue;
                    }
                    if (prescribedRow[i]) { // inside a FAB: the material velocity
                        uRow[i] = ub(i, j, k);
                        continue;
                    }
                    const Vec3d x = spec.faceCenter(axis, i, j, k);
                    Vec3d g;
                    for (int a = 0; a < 3; ++a) {
                        Vec3d lo = x, hi = x;
                        lo[a] -= 0.5 * spec.dx;
                        hi[a] += 0.5 * spec.dx;
                        g[a] = phiAt(hi) - phiAt(lo);
                    }
                    const Vec3d normal = normalized(g);
                    const double tangential = 1.0 - normal[axis] * normal[axis];
                    const double b = ub(i, j, k);
                    uRow[i] = b + (uRow[i] - b) * tangential;
                }
            }
        });
    }
}

} // namespace fabsim::extrapolation
