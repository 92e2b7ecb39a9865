/// @brief Zhu-Bridson particle surface with mirrored domain walls; volume and height probes.
#include "fabsim/solver/LiquidSurface.h"

#include "fabsim/core/CellBox.h"
#include "fabsim/core/Parallel.h"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace fabsim::surface {

namespace {

/// Reflect an out-of-range cell index back into [0, n), flipping the coordinate `x` across
/// the wall each time (so thin slabs one cell thick mirror repeatedly).
inline int mirrorCell(int c, int n, double& x, double lo, double hi)
{
    while (c < 0 || c >= n) {
        if (c < 0) {
            c = -1 - c;
            x = 2.0 * lo - x;
        } else {
            c = 2 * n - 1 - c;
            x = 2.0 * hi - x;
        }
    }
    return c;
}

/// One axis of `boxSum`: dst = the sum of src over [c - h, c + h] along `axis` (walls mirrored),
/// for each of the grid's lines along it. Away from the walls by a running sum (the previous
/// cell's sum, one value added and one removed): exact for the integer-valued sums it is used
/// for (counts, and counts as floats below 2^24), so it equals the direct sum bit for bit, and
/// it reads 3 values per cell where the direct sum read 2 h + 1.
template <typename T>
void boxSumAxis(const Vec3i& res, int h, int axis, const Array3<T>& src, Array3<T>& dst)
{
    using Wide = std::conditional_t<std::is_integral_v<T>, int64_t, T>;
    const int n = res[axis];
    const Vec3<size_t> strides = src.strides();
    const size_t stride = strides[size_t(axis)];
    // The lines: along x, one per (j, k); along y and z, a whole row of x at a time (neighbouring
    // lines side by side, which the compiler vectorises).
    const int width = axis == 0 ? 1 : res[0];
    const int otherAxis = axis == 2 ? 1 : 2; // the axis the tasks split (z, or y for the z pass)
    const int lines = axis == 0 ? res[1] : 1;
    const auto directSum = [&](const T* line, int c, int i) {
        Wide sum = 0;
        for (int d = -h; d <= h; ++d) sum += line[size_t(mirrorIndex(c + d, n)) * stride + size_t(i)];
        return sum;
    };
    parallelFor(0, size_t(res[otherAxis]), [&](size_t task) {
        for (int line = 0; line < lines; ++line) {
            // The first element of the line (or row of lines) at c = 0.
            const size_t base = axis == 0 ? size_t(line) * strides[1] + task * strides[2]
                                          : task * strides[size_t(otherAxis)];
            const T* in = src.data() + base;
            T* out = dst.data() + base;
            for (int c = 0; c < n; ++c) {
                T* o = out + size_t(c) * stride;
                if (c - h - 1 >= 0 && c + h < n) {
                    const T* before = o - stride; // the previous sum: exact, so it carries the running sum
                    const T* enter = in + size_t(c + h) * stride;
                    const T* leave = in + size_t(c - h - 1) * stride;
                    for (int i = 0; i < width; ++i) o[i] = T(Wide(before[i]) + Wide(enter[i]) - Wide(leave[i]));
                } else {
                    for (int i = 0; i < width; ++i) o[i] = T(directSum(in, c, i));
                }
            }
        }
    }, 1);
}

/// sums[c] = sum of value(c') over the (2h+1)^3 box of cells c' around c (walls mirrored), by
/// three separable passes. The values must be integers (the running sums are exact only then).
template <typename T, typename Value>
void boxSum(const Vec3i& res, int h, Value&& value, Array3<T>& sums, Array3<T>& scratch)
{
    sums.resize(res);
    scratch.resize(res);
    parallelFor(0, sums.count(), [&](size_t c) { sums[c] = T(value(c)); }, 8192);
    boxSumAxis(res, h, 0, sums, scratch);
    boxSumAxis(res, h, 1, scratch, sums);
    boxSumAxis(res, h, 2, sums, scratch);
    std::swap(sums, scratch);
}

/// The radius (m) of the particles of each cell. A particle among many (a flat or curved free
/// surface, the bulk) takes `particleRadius`, which puts the zero level of a layered block on its
/// top. Sparse particles (spray, sheets one particle thick) take `sparseRadius` instead: with
/// 0.51 dx an isolated particle encloses 4.4 times its volume dx^3 / ppc, a sheet one particle
/// thick twice its thickness, and the spray of a dam break measured +5.6% of the liquid volume
/// at the dx / 4 sampling limit. Sparse = few particles in the 3^3 cells around (walls mirrored):
/// fill f below 0.12 of 27 ppc takes the sparse radius, above 0.3 the full one, smoothly between
/// (a flat surface's cells have f >= 0.5, a one-particle sheet 0.17).
void particleRadii(const std::vector<uint32_t>& cellStart, const GridSpec& spec, const Params& params,
                   int particlesPerCell, const CellBox& active, Array3<float>& radius)
{
    // Only cells that hold particles read their radius (gatherCandidates), so only they sum
    // their 3^3 block, a z-layer at a time: along x the sorted particles' cell starts are a
    // prefix sum, so a row of three cells is one difference (walls mirrored: the cell beyond a
    // wall is the wall's own). The sums are integers, as the separable box sum's were, so the
    // radii are the same bit for bit, and a grid mostly empty (a window in a large domain)
    // costs its particles' cells instead of five passes over every cell.
    const Vec3i n = spec.resolution;
    radius.resize(n, 0.0f);
    const double full = 27.0 * particlesPerCell, lo = 0.12, hi = 0.3;
    const auto rowOfThree = [&](size_t row, int i) -> uint32_t {
        const uint32_t* c = cellStart.data() + row;
        if (i > 0 && i + 1 < n[0]) return c[i + 2] - c[i - 1];
        if (n[0] == 1) return 3 * (c[1] - c[0]);
        if (i == 0) return 2 * (c[1] - c[0]) + (c[2] - c[1]);
        return 2 * (c[i + 1] - c[i]) + (c[i] - c[i - 1]); // i = n - 1
    };
    // Every particle's cell lies in `active`.
    parallelForLayers(active.lo[2], active.hi[2], [&](int k) {
        for (int j = active.lo[1]; j < active.hi[1]; ++j) {
            const size_t row = radius.index(0, j, k);
            for (int i = active.lo[0]; i < active.hi[0]; ++i) {
                if (cellStart[row + size_t(i) + 1] == cellStart[row + size_t(i)]) continue;
                uint32_t sum = 0;
                for (int dk = -1; dk <= 1; ++dk)
                    for (int dj = -1; dj <= 1; ++dj) sum += rowOfThree(radius.mirroredIndex(0, j + dj, k + dk), i);
                const double u = std::clamp((float(sum) / full - lo) / (hi - lo), 0.0, 1.0);
                const double s = u * u * (3.0 - 2.0 * u);
                radius[row + size_t(i)] =
                    float((params.sparseRadius + (params.particleRadius - params.sparseRadius) * s) * spec.dx);
            }
        }
    });
}

/// Four floats to a vector register (GCC/Clang vector extensions).
using Float4 = float __attribute__((vector_size(16)));

/// A particle that can reach a group of points: its position relative to the group's centre
/// (mirrored across the walls: a cell beyond a wall holds its mirror image's particles) and its
/// radius, in single precision: the offsets are under R + sqrt(3) dx (a block's edges span two
/// cells), so a float keeps about 1e-7 dx of them.
struct Candidate {
    float x, y, z, r;
};

/// The widest gather spans 2 h + 3 cells per axis (a block's 2 cells, h either side and the
/// crossings' next cell): the per-axis tables of `gatherCandidates` hold that many.
constexpr int kMaxSpan = 2 * kMaxKernelCells + 3;

/// The particles of the cells first .. last (inclusive; walls mirrored) within R of the box
/// `centre` +- `half`, cell by cell (x fastest). Cells wholly out of reach are
/// skipped; the per-particle test keeps a margin, and a kept particle out of reach adds exact
/// zeros. For points in one cell c, first = c - h and last = c + h hold every particle within R;
/// for the points on a block's edges, which reach the next cell's centre, last = c + h + 1.
/// Writes them to the front of `out`, which only grows (a grown vector zeroes its new elements,
/// which per cell cost as much as the test), and returns their count.
size_t gatherCandidates(const Particles& particles, const std::vector<uint32_t>& cellStart, const Array3<float>& radius,
                        const GridSpec& spec, double R, const Vec3i& first, const Vec3i& last, const Vec3d& centre,
                        const Vec3d& half, std::vector<Candidate>& out)
{
    const Vec3i res = spec.resolution;
    const Vec3d lo = spec.origin, hi = spec.maxCorner();
    const double dx = spec.dx;
    const double reach2 = R * R * (1.0 + 1e-4);
    const std::vector<Vec3f>& stored = particles.storedPositions();
    const Vec3d shift = particles.origin() - centre; // stored offsets -> offsets from the centre
    static_assert(sizeof(Vec3f) == 12 && sizeof(Candidate) == sizeof(Float4));
    Float4 shiftHi, shiftLo, halfF;
    for (int a = 0; a < 3; ++a) {
        shiftHi[a] = float(shift[a]);
        shiftLo[a] = float(shift[a] - double(shiftHi[a]));
        halfF[a] = float(half[a]);
    }
    shiftHi[3] = shiftLo[3] = halfF[3] = 0.0f;
    const float reach2F = float(reach2);
    // Per axis, each cell's squared gap to the group's box and its mirrored index: the cell's
    // box is where its particles appear, mirrored or not.
    double gap2[3][kMaxSpan];
    int index[3][kMaxSpan];
    for (int a = 0; a < 3; ++a) {
        assert(last[a] - first[a] < kMaxSpan);
        for (int n = first[a]; n <= last[a]; ++n) {
            const double cellLo = lo[a] + n * dx - centre[a];
            const double g = std::max({cellLo - half[a], -half[a] - (cellLo + dx), 0.0});
            gap2[a][n - first[a]] = g * g;
            index[a][n - first[a]] = mirrorIndex(n, res[a]);
        }
    }
    size_t kept = 0;
    for (int nk = first[2]; nk <= last[2]; ++nk)
        for (int nj = first[1]; nj <= last[1]; ++nj) {
            const int dk = nk - first[2], dj = nj - first[1];
            const double rowGap2 = gap2[1][dj] + gap2[2][dk];
            if (rowGap2 >= reach2) continue;
            const int cj = index[1][dj], ck = index[2][dk];
            const size_t row = size_t(res[0]) * (size_t(cj) + size_t(res[1]) * ck);
            for (int ni = first[0]; ni <= last[0]; ++ni) {
                const int di = ni - first[0];
                if (gap2[0][di] + rowGap2 >= reach2) continue; // no particle of the cell within reach
                const int ci = index[0][di];
                const size_t cell = size_t(ci) + row;
                const bool mirrored = ci != ni || cj != nj || ck != nk;
                const float rCell = radius[cell];
                // Room for all of the cell's particles, written without a branch and kept by
                // advancing the end only past those within reach.
                const uint32_t begin = cellStart[cell], end = cellStart[cell + 1];
                const size_t room = kept + (end - begin);
                if (room > out.size()) out.resize(std::max(room, 2 * out.size()));
                Candidate* next = out.data() + kept;
                if (!mirrored) {
                    // One particle to a vector: its offset from the centre in single precision,
                    // the shift added as a rounded part and its remainder (about 1 ulp of the
                    // offset, where the double sum rounded once), and the box test in floats
                    // with the margin above. This loop was 10% of a 64^3 dam-break step in
                    // doubles, one coordinate at a time (bench/RESULTS.md issue #9). The 16-byte
                    // load reads the next particle's x as the fourth lane, which the radius
                    // replaces; the array's last particle is read by its 12 bytes.
                    uint32_t p = begin;
                    const uint32_t wideEnd = std::min<uint32_t>(end, uint32_t(stored.size() - 1));
                    const auto keep = [&](Float4 x) {
                        x = (x + shiftHi) + shiftLo;
                        const Float4 a = x < 0.0f ? -x : x;
                        const Float4 g = a - halfF;
                        const Float4 gPos = g > 0.0f ? g : 0.0f;
                        const Float4 g2 = gPos * gPos;
                        x[3] = rCell;
                        std::memcpy(next, &x, sizeof(Candidate));
                        next += g2[0] + g2[1] + g2[2] < reach2F;
                    };
                    for (; p < wideEnd; ++p) {
                        Float4 x;
                        std::memcpy(&x, reinterpret_cast<const std::byte*>(stored.data()) + size_t(p) * sizeof(Vec3f), sizeof(Float4));
                        keep(x);
                    }
                    for (; p < end; ++p) keep(Float4{stored[p][0], stored[p][1], stored[p][2], 0.0f});
                    kept = size_t(next - out.data());
                    continue;
                }
                // A cell beyond a wall: its mirror image's particles, reflected, in doubles.
                const Vec3i n(ni, nj, nk);
                for (uint32_t p = begin; p < end; ++p) {
                    const Vec3f& s = stored[p];
                    Vec3d xp(shift[0] + s[0], shift[1] + s[1], shift[2] + s[2]);
                    xp += centre;
                    mirrorCell(n[0], res[0], xp[0], lo[0], hi[0]);
                    mirrorCell(n[1], res[1], xp[1], lo[1], hi[1]);
                    mirrorCell(n[2], res[2], xp[2], lo[2], hi[2]);
                    xp -= centre;
                    double particleGap2 = 0;
                    for (int a = 0; a < 3; ++a) {
                        const double g = std::max(std::abs(xp[a]) - half[a], 0.0);
                        particleGap2 += g * g;
                    }
                    *next = {float(xp[0]), float(xp[1]), float(xp[2]), rCell};
                    next += particleGap2 < reach2;
                }
                kept = size_t(next - out.data());
            }
        }
    return kept;
}

/// The Zhu-Bridson distance at up to kLaneCount points at once over shared candidates: the lanes
/// are independent sums, each adding the candidates in order, four floats to a vector register
/// (GCC/Clang vector extensions; the compilers do not vectorise this form across points). With
/// kSlope, also d phi / d x_axes[l] at each point l (analytic), for the crossings' Newton search.
constexpr int kLanes = 8;
static_assert(kLanes >= 8, "buildLiquidSdf sums the 8 cells of a 2 x 2 x 2 block in one call");

template <bool kSlope, int kLaneCount = kLanes>
void kernelDistances(const Candidate* cand, size_t n, const Vec3d& centre, const Vec3d* points, const int* axes, int count,
                     double R, double* phi, double* slope)
{
    static_assert(kLaneCount % 4 == 0, "lanes come four to a vector");
    constexpr int kVectors = kLaneCount / 4;
    const float invR2 = float(1.0 / (R * R));
    Float4 px[kVectors] = {}, py[kVectors] = {}, pz[kVectors] = {};
    Float4 ex[kVectors] = {}, ey[kVectors] = {}, ez[kVectors] = {}; // each lane's axis, one-hot
    Float4 ws[kVectors] = {}, wx[kVectors] = {}, wy[kVectors] = {}, wz[kVectors] = {}, wr[kVectors] = {};
    Float4 dws[kVectors] = {}, dwx[kVectors] = {}, dwy[kVectors] = {}, dwz[kVectors] = {}, dwr[kVectors] = {};
    for (int l = 0; l < kLaneCount; ++l) {
        const Vec3d x = l < count ? points[l] - centre : Vec3d(4.0 * R); // padding lanes see no particle
        px[l / 4][l % 4] = float(x[0]);
        py[l / 4][l % 4] = float(x[1]);
        pz[l / 4][l % 4] = float(x[2]);
        if constexpr (kSlope)
            if (l < count) {
                ex[l / 4][l % 4] = axes[l] == 0;
                ey[l / 4][l % 4] = axes[l] == 1;
                ez[l / 4][l % 4] = axes[l] == 2;
            }
    }
    const Float4 zero = {0.0f, 0.0f, 0.0f, 0.0f};
    const float slopeScale = 6.0f * invR2; // d w / d x_a = 6 t^2 (x_p - x)_a / R^2
    for (size_t q = 0; q < n; ++q) {
        const float cx = cand[q].x, cy = cand[q].y, cz = cand[q].z, cr = cand[q].r;
        for (int v = 0; v < kVectors; ++v) {
            const Float4 ox = cx - px[v], oy = cy - py[v], oz = cz - pz[v]; // x_p - x
            const Float4 s = 1.0f - (ox * ox + oy * oy + oz * oz) * invR2;
            const Float4 t = s > zero ? s : zero; // zero out of reach
            const Float4 w = t * t * t;
            ws[v] += w;
            wx[v] += cx * w;
            wy[v] += cy * w;
            wz[v] += cz * w;
            wr[v] += w * cr;
            if constexpr (kSlope) {
                const Float4 dw = slopeScale * t * t * (ex[v] * ox + ey[v] * oy + ez[v] * oz);
                dws[v] += dw;
                dwx[v] += cx * dw;
                dwy[v] += cy * dw;
                dwz[v] += cz * dw;
                dwr[v] += dw * cr;
            }
        }
    }
    for (int l = 0; l < count; ++l) {
        const int v = l / 4, lane = l % 4;
        const double wsum = ws[v][lane];
        if (wsum <= 0) {
            phi[l] = R;
            if constexpr (kSlope) slope[l] = 1.0;
            continue;
        }
        // [Zhu & Bridson 2005, Sec. 4]: phi = |x - xbar| - rbar, both kernel-weighted averages.
        const Vec3d xbar = Vec3d(wx[v][lane], wy[v][lane], wz[v][lane]) / wsum; // relative to the centre
        const double rbar = double(wr[v][lane]) / wsum;
        const Vec3d away = points[l] - (centre + xbar);
        const double distance = length(away);
        phi[l] = distance - rbar;
        if constexpr (kSlope) {
            const double dwsum = dws[v][lane];
            const Vec3d dxbar = (Vec3d(dwx[v][lane], dwy[v][lane], dwz[v][lane]) - xbar * dwsum) / wsum;
            Vec3d axis(0.0);
            axis[axes[l]] = 1.0;
            const double drbar = (double(dwr[v][lane]) - rbar * dwsum) / wsum;
            slope[l] = (distance > 0 ? dot(away, axis - dxbar) / distance : 1.0) - drbar;
        }
    }
}

/// The search for phi's zero on the edge from the centre of `cell` to the next centre along
/// `axis`, as a fraction t of dx, between phi = f0 and f1 of opposite signs: Newton on the
/// analytic slope from the linear guess, kept inside the shrinking sign bracket (bisection when
/// a step would leave it), until a step is under 3e-3 dx (the error after it ~1e-5 dx, above
/// the single-precision sums' ~1e-6 dx) or 4 evaluations. One evaluation at a time (`advance`), so that a block's edges share each pass.
struct EdgeSearch {
    int cell[3];
    int axis;
    bool negativeAtStart;
    bool done;
    int evaluations;
    double t0, t1, t;

    /// Left uninitialised (trivial): every block declares 24, and fills only those it uses.
    EdgeSearch() = default;
    EdgeSearch(const Vec3i& c, int a, double f0, double f1)
        : cell{c[0], c[1], c[2]}, axis(a), negativeAtStart(f0 < 0), done(false), evaluations(0), t0(0), t1(1),
          t(f0 / (f0 - f1))
    {
    }

    /// Takes phi and d phi / d x_axis at the current t.
    void advance(double ft, double slope, double dx)
    {
        if ((ft < 0) == negativeAtStart) t0 = t;
        else t1 = t;
        const double step = slope != 0 ? -ft / (slope * dx) : 0.0;
        double next = t + step;
        if (!(next > t0 && next < t1)) next = 0.5 * (t0 + t1);
        const double change = std::abs(next - t);
        t = next;
        done = change < 3e-3 || ++evaluations == 4; // Newton: the error after a step of e is about e^2 / dx
    }
};
static_assert(std::is_trivially_default_constructible_v<EdgeSearch>);

/// Calls block(first, last, cand) for each 2 x 2 x 2 block of cells first .. last (clipped at
/// the grid's ends) of `box`, with a candidate buffer kept per task. Tasks are rows of blocks along x,
/// not z-layers: the liquid of a settled dam break lies in a few layers, and layers left one of
/// two threads idle for much of the stage. Each block's cells belong to it alone.
template <typename Block>
void forEachBlock(const Vec3i& res, const CellBox& box, Block&& block)
{
    // The box's low corner is even (CellBox), so its blocks are the grid's.
    assert(box.lo[0] % 2 == 0 && box.lo[1] % 2 == 0 && box.lo[2] % 2 == 0);
    const Vec3i blocks0 = box.lo / 2;
    const int blocksX = (box.hi[0] - box.lo[0] + 1) / 2, blocksY = (box.hi[1] - box.lo[1] + 1) / 2;
    const int rows = blocksY * ((box.hi[2] - box.lo[2] + 1) / 2);
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 1), [&](const tbb::blocked_range<int>& range) {
        std::vector<Candidate> cand; // reused across the task's blocks
        for (int row = range.begin(); row != range.end(); ++row)
            for (int b = 0; b < blocksX; ++b) {
                const Vec3i first(2 * (blocks0[0] + b), 2 * (blocks0[1] + row % blocksY), 2 * (blocks0[2] + row / blocksY));
                const Vec3i last(std::min(first[0] + 1, res[0] - 1), std::min(first[1] + 1, res[1] - 1),
                                 std::min(first[2] + 1, res[2] - 1));
                block(first, last, cand);
            }
    });
}

} // namespace

int kernelCells(const Params& params)
{
    // The radius is checked as a double first: a huge or infinite one would overflow the int.
    if (!(params.kernelRadius > 0.0 && params.kernelRadius <= double(kMaxKernelCells)))
        throw std::invalid_argument("surface::Params::kernelRadius must lie in (0, " + std::to_string(kMaxKernelCells) +
                                    "] voxels, got " + std::to_string(params.kernelRadius));
    return int(std::ceil(params.kernelRadius));
}

void buildLiquidSdf(const Particles& particles, const std::vector<uint32_t>& cellStart, MacGrid& grid,
                    const Params& params, StageTimes* times, std::vector<SurfaceShift>* shifts)
{
    if (shifts) shifts->clear();
    ScopedStageTimer timer(times, Stage::Surface);
    const GridSpec& spec = grid.spec();
    const Vec3i res = spec.resolution;
    const double R = params.kernelRadius * spec.dx;
    const double r = params.particleRadius * spec.dx;
    const double dx = spec.dx;
    const int h = kernelCells(params);
    const int full = (2 * h + 1) * (2 * h + 1) * (2 * h + 1);
    // Scratch is released as soon as it is used: this stage's temporaries were the step's
    // second-largest at 128^3 (bench/RESULTS.md issue #9).
    // Counts in the box (the cells within h + 1 of an inner side hold no particle, so the box
    // sum's mirror there reads zeros, and at a domain wall the box's side is the wall: the
    // counts are the whole grid's), phi = R beyond it.
    const CellBox active = particleBox(cellStart, res, h + 1);
    const Vec3i boxSize = active.size();
    Array3<uint16_t> counts; // over the box, indexed from box.lo
    Array3<float> radius;
    Array3<double>& phi = grid.liquidPhi();
    if (!active.covers(res)) parallelFor(0, phi.count(), [&](size_t c) { phi[c] = R; }, 1 << 14);
    if (active.empty()) return;
    {
        Array3<uint16_t> scratch;
        boxSum(boxSize, h, [&](size_t c) { // counts is the box's size when its values are asked
            const Vec3i g = active.lo + counts.coordinates(c);
            const size_t cell = phi.index(g[0], g[1], g[2]);
            return uint16_t(cellStart[cell + 1] > cellStart[cell]);
        }, counts, scratch);
        particleRadii(cellStart, spec, params, params.particlesPerCell, active, radius);
    }
    // Cells that see no particle within the kernel, or particles in every cell of it, take the
    // saturated values. The others are summed in blocks of 2 x 2 x 2 cells, the block's centres
    // together over one gather of the particles that can reach any of them (kernelDistances):
    // each particle is read once per block instead of once per cell. The sums are single
    // precision relative to the block's centre (1e-7 dx). The exact-crossing pass below
    // searches the zero on the edges whose ends' signs here differ, from the linear guess of
    // these values; with exactCrossings off, phi is these values.
    forEachBlock(res, active, [&](const Vec3i& first, const Vec3i& last, std::vector<Candidate>& cand) {
        Vec3d points[kLanes];
        Vec3i cells[kLanes];
        double values[kLanes];
        int count = 0;
        Aabb box;
        for (int k = first[2]; k <= last[2]; ++k)
            for (int j = first[1]; j <= last[1]; ++j)
                for (int i = first[0]; i <= last[0]; ++i) {
                    // A block's second cell may lie past the box's odd high side: no particle there.
                    const bool inBox = i < active.hi[0] && j < active.hi[1] && k < active.hi[2];
                    const int seen = inBox ? counts(i - active.lo[0], j - active.lo[1], k - active.lo[2]) : 0;
                    if (seen == 0 || seen == full) {
                        phi(i, j, k) = seen == 0 ? R : -r;
                        continue;
                    }
                    cells[count] = {i, j, k};
                    points[count] = spec.cellCenter(i, j, k);
                    box.min = cwiseMin(box.min, points[count]);
                    box.max = cwiseMax(box.max, points[count]);
                    ++count;
                }
        if (count == 0) return;
        const Vec3d centre = 0.5 * (box.min + box.max), half = 0.5 * (box.max - box.min);
        const size_t found = gatherCandidates(particles, cellStart, radius, spec, R, first - Vec3i(h),
                                              last + Vec3i(h), centre, half, cand);
        // Four lanes where four cells or fewer need sums: each lane's sum is the same either way.
        if (count <= 4) kernelDistances<false, 4>(cand.data(), found, centre, points, nullptr, count, R, values, nullptr);
        else kernelDistances<false>(cand.data(), found, centre, points, nullptr, count, R, values, nullptr);
        for (int n = 0; n < count; ++n) phi(cells[n][0], cells[n][1], cells[n][2]) = float(values[n]); // single-precision sums
    });
    counts = Array3<uint16_t>();
    if (!params.exactCrossings) return;
    // The Zhu-Bridson function is a distance only outside the liquid (inside it saturates toward
    // -rbar), so linear interpolation between cell centres, which the ghost-fluid pressure and
    // every probe use, misplaces its zero by up to 0.01 dx, periodically in the sub-cell position
    // of the surface. A small wave's restoring force follows the slope of that error, +-6%:
    // frequencies were off by up to 3.7% at 0.2-cell amplitudes (bench/RESULTS.md, issue #8).
    // So each cell next to the surface takes the distance to the function's exact zero: the
    // crossing on each axis edge by Newton on the continuous function, and the distance to
    // the plane through those crossings, 1 / sqrt(sum 1 / d_a^2), which is exact for a plane.
    // The crossings are searched per 2 x 2 x 2 block as the values above were summed: the edges
    // from the block's cells to their +axis neighbours whose ends' signs differ, each Newton
    // round evaluating all of the block's unfinished edges together over one gather of the
    // particles that can reach any point of them.
    Array3<Vec3<float>> crossing(res, Vec3<float>(-1.0f)); // fraction along +axis from this cell, -1 = none
    forEachBlock(res, active, [&](const Vec3i& first, const Vec3i& last, std::vector<Candidate>& cand) {
        // Four lanes, one vector: the slope's sums beside the value's fill the registers.
        constexpr int kSlopeLanes = 4;
        constexpr int kRing = 24;    // 8 cells x 3 axes: no more are ever waiting
        EdgeSearch edges[kRing];
        int active[kRing];
        Vec3d points[kSlopeLanes];
        int axes[kSlopeLanes];
        double values[kSlopeLanes], slopes[kSlopeLanes];
        int count = 0;
        Aabb box; // of every point an edge's search can visit
        for (int k = first[2]; k <= last[2]; ++k)
            for (int j = first[1]; j <= last[1]; ++j)
                for (int i = first[0]; i <= last[0]; ++i)
                    for (int a = 0; a < 3; ++a) {
                        Vec3i n(i, j, k);
                        if (++n[a] >= res[a]) continue;
                        const double f0 = phi(i, j, k), f1 = phi(n[0], n[1], n[2]);
                        if ((f0 < 0) == (f1 < 0)) continue;
                        edges[count++] = EdgeSearch({i, j, k}, a, f0, f1);
                        box.min = cwiseMin(box.min, spec.cellCenter(i, j, k));
                        box.max = cwiseMax(box.max, spec.cellCenter(n[0], n[1], n[2]));
                    }
        if (count == 0) return;
        const Vec3d centre = 0.5 * (box.min + box.max), half = 0.5 * (box.max - box.min);
        const size_t found = gatherCandidates(particles, cellStart, radius, spec, R, first - Vec3i(h),
                                              last + Vec3i(h + 1), centre, half, cand);
        // The unfinished edges wait in a ring; each evaluation takes the first kSlopeLanes and
        // puts back those that need another step, so the lanes stay full until the last few
        // (an edge's search does not depend on which edges share its evaluation).
        int head = 0, tail = 0;
        for (int e = 0; e < count; ++e) active[tail++ % kRing] = e;
        while (head != tail) {
            const int lanes = std::min(kSlopeLanes, tail - head);
            int taken[kSlopeLanes];
            for (int l = 0; l < lanes; ++l) {
                taken[l] = active[head++ % kRing];
                const EdgeSearch& edge = edges[taken[l]];
                points[l] = spec.cellCenter(edge.cell[0], edge.cell[1], edge.cell[2]);
                points[l][edge.axis] += edge.t * dx;
                axes[l] = edge.axis;
            }
            kernelDistances<true, kSlopeLanes>(cand.data(), found, centre, points, axes, lanes, R, values, slopes);
            for (int l = 0; l < lanes; ++l) {
                EdgeSearch& edge = edges[taken[l]];
                edge.advance(values[l], slopes[l], dx);
                if (!edge.done) active[tail++ % kRing] = taken[l];
            }
        }
        for (int e = 0; e < count; ++e)
            crossing(edges[e].cell[0], edges[e].cell[1], edges[e].cell[2])[edges[e].axis] = float(std::clamp(edges[e].t, 0.0, 1.0));
    });
    // In place: a cell's new value reads only the crossings and its own sign.
    // A row at a time, with the rows below it in y and z (the cells below along each axis).
    parallelForLayers(active.lo[2], active.hi[2], [&](int k) {
        for (int j = active.lo[1]; j < active.hi[1]; ++j) {
            const CrossingRow row(crossing, j, k);
            for (int i = active.lo[0]; i < active.hi[0]; ++i) {
                double inverseSquare = 0;
                for (int a = 0; a < 3; ++a) {
                    double d = std::numeric_limits<double>::infinity();
                    const float up = row.up(i, a), down = row.below(i, a);
                    if (up >= 0) d = up;
                    if (down >= 0) d = std::min(d, 1.0 - down);
                    if (std::isfinite(d)) inverseSquare += 1.0 / std::max(d * d, 1e-12);
                }
                if (inverseSquare > 0) phi(i, j, k) = std::copysign(dx / std::sqrt(inverseSquare), phi(i, j, k) < 0 ? -1.0 : 1.0);
            }
        }
    });
    if (params.curvatureCorrection)
        correctCurvatureBias(crossing, phi, spec, kernelCurvature(params.kernelRadius, params.particleRadius).bias, active.lo,
                             active.hi, shifts);
}

void sampleLiquidSdf(const Particles& particles, const std::vector<uint32_t>& cellStart, const GridSpec& spec,
                     const Params& params, const std::vector<Vec3d>& points, std::vector<float>& phi)
{
    Array3<float> radius;
    particleRadii(cellStart, spec, params, params.particlesPerCell, particleBox(cellStart, spec.resolution, 0), radius);
    // As buildLiquidSdf: a point whose cell sees no particle within the kernel, or particles in
    // every cell of it, takes the saturated value without summing the kernel (an output band
    // along a FAB's walls lies mostly deep in the water).
    const int h = kernelCells(params);
    const int full = (2 * h + 1) * (2 * h + 1) * (2 * h + 1);
    Array3<uint16_t> counts, countScratch;
    boxSum(spec.resolution, h, [&](size_t c) { return uint16_t(cellStart[c + 1] > cellStart[c]); }, counts, countScratch);
    const double R = params.kernelRadius * spec.dx, r = params.particleRadius * spec.dx;
    phi.resize(points.size());
    // Consecutive points in one cell (an output band lists each cell's voxels together) share
    // one gather of the particles that can reach them, and are summed together: the particles
    // are read once per cell instead of once per voxel, and those out of reach of every voxel
    // of the cell are dropped before the kernel.
    std::vector<uint8_t> startsRun(points.size());
    parallelFor(0, points.size(), [&](size_t n) {
        startsRun[n] = n == 0 || spec.cellOf(points[n]) != spec.cellOf(points[n - 1]);
    }, 8192);
    std::vector<size_t> runStart;
    for (size_t n = 0; n < points.size(); ++n)
        if (startsRun[n]) runStart.push_back(n);
    runStart.push_back(points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, runStart.size() - 1, 16), [&](const tbb::blocked_range<size_t>& runs) {
        std::vector<Candidate> cand; // one per task, reused across its cells
        for (size_t run = runs.begin(); run != runs.end(); ++run) {
            const size_t begin = runStart[run], end = runStart[run + 1];
            const Vec3i cell = spec.cellOf(points[begin]);
            const int count = counts(cell[0], cell[1], cell[2]);
            if (count == 0 || count == full) {
                std::fill(phi.begin() + begin, phi.begin() + end, float(count == 0 ? R : -r));
                continue;
            }
            Aabb box;
            for (size_t n = begin; n < end; ++n)
                for (int a = 0; a < 3; ++a) {
                    box.min[a] = std::min(box.min[a], points[n][a]);
                    box.max[a] = std::max(box.max[a], points[n][a]);
                }
            const Vec3d centre = 0.5 * (box.min + box.max), half = 0.5 * (box.max - box.min);
            const size_t found = gatherCandidates(particles, cellStart, radius, spec, R, cell - Vec3i(h), cell + Vec3i(h), centre, half, cand);
            for (size_t n = begin; n < end; n += kLanes) {
                const int lanes = int(std::min<size_t>(kLanes, end - n));
                double values[kLanes];
                kernelDistances<false>(cand.data(), found, centre, &points[n], nullptr, lanes, R, values, nullptr);
                for (int l = 0; l < lanes; ++l) phi[n + size_t(l)] = float(values[l]);
            }
        }
    });
}

double liquidFraction(const Array3<double>& phi, const Vec3i& ijk, double dx)
{
    // phi is a distance only near its zero level (inside it saturates at -r), so cells near the
    // surface are integrated exactly along their steepest axis: on 4 x 4 lines through the cell
    // the trilinear interpolant is linear on each half of the line, and the negative length of
    // a linear piece is closed-form. Point sampling instead quantises a flat surface to 1/8 cell.
    const double centre = phi(ijk[0], ijk[1], ijk[2]);
    if (centre >= 1.5 * dx) return 0.0;
    if (centre <= -1.5 * dx) return 1.0;
    const Vec3i res = phi.size();
    // Every sample below interpolates phi from the cells ijk - 1 .. ijk + 1, clamped at the
    // grid's ends as Array3::sampleLinear clamps: read once into v[dk][dj][di]. Where they all
    // share a sign, so does the interpolant, and the cell is full or empty exactly. That
    // settles most cells of the band.
    double v[3][3][3];
    int negative = 0;
    for (int dk = 0; dk < 3; ++dk)
        for (int dj = 0; dj < 3; ++dj)
            for (int di = 0; di < 3; ++di) {
                const int i = std::clamp(ijk[0] + di - 1, 0, res[0] - 1), j = std::clamp(ijk[1] + dj - 1, 0, res[1] - 1),
                          k = std::clamp(ijk[2] + dk - 1, 0, res[2] - 1);
                v[dk][dj][di] = phi(i, j, k);
                negative += v[dk][dj][di] < 0;
            }
    if (negative == 0) return 0.0;
    if (negative == 27) return 1.0;
    const auto at = [&](const int (&d)[3]) { return v[d[2]][d[1]][d[0]]; }; // d in 0..2 per axis
    int axis = 0;
    double steepest = -1;
    for (int a = 0; a < 3; ++a) {
        int lo[3] = {1, 1, 1}, hi[3] = {1, 1, 1};
        lo[a] = 0;
        hi[a] = 2;
        const double g = std::abs(at(hi) - at(lo));
        if (g > steepest) {
            steepest = g;
            axis = a;
        }
    }
    const int b1 = (axis + 1) % 3, b2 = (axis + 2) % 3;
    constexpr int kLines = 4;
    const auto negativeLength = [](double a, double b) { // fraction of [0, 1] where a + (b - a) t < 0
        if (a < 0 && b < 0) return 1.0;
        if (a >= 0 && b >= 0) return 0.0;
        const double t = a / (a - b);
        return a < 0 ? t : 1.0 - t;
    };
    const auto lerp = [](double a, double b, double s) { return a + (b - a) * s; };
    double inside = 0;
    for (int s2 = 0; s2 < kLines; ++s2)
        for (int s1 = 0; s1 < kLines; ++s1) {
            // The line through the cell along `axis` at offsets o1, o2 (cells) across it: the
            // bilinear interpolant of each of the three layers along the axis, then the samples
            // half a cell below, at and half a cell above the centre, linear between the layers.
            const double o1 = (s1 + 0.5) / kLines - 0.5, o2 = (s2 + 0.5) / kLines - 0.5;
            const int n1 = o1 < 0 ? 0 : 1, n2 = o2 < 0 ? 0 : 1; // the lower node of each pair
            const double frac1 = o1 < 0 ? 1.0 + o1 : o1, frac2 = o2 < 0 ? 1.0 + o2 : o2;
            double layer[3];
            for (int l = 0; l < 3; ++l) {
                const auto node = [&](int e1, int e2) {
                    int d[3];
                    d[axis] = l;
                    d[b1] = n1 + e1;
                    d[b2] = n2 + e2;
                    return at(d);
                };
                layer[l] = lerp(lerp(node(0, 0), node(1, 0), frac1), lerp(node(0, 1), node(1, 1), frac1), frac2);
            }
            const double pLo = lerp(layer[0], layer[1], 0.5), pMid = layer[1], pHi = lerp(layer[1], layer[2], 0.5);
            inside += 0.5 * (negativeLength(pLo, pMid) + negativeLength(pMid, pHi));
        }
    return inside / (kLines * kLines);
}

double liquidVolume(const MacGrid& grid)
{
    const Array3<double>& phi = grid.liquidPhi();
    const double dx = grid.spec().dx;
    const double cells = parallelSum<double>(0, phi.count(), [&](size_t c) {
        // liquidFraction's own first test, before the index divisions of `coordinates`.
        if (phi[c] >= 1.5 * dx) return 0.0;
        if (phi[c] <= -1.5 * dx) return 1.0;
        return liquidFraction(phi, phi.coordinates(c), dx);
    }, 1024);
    return cells * dx * dx * dx;
}

double surfaceHeightAbove(const MacGrid& grid, const Vec3d& probe)
{
    const GridSpec& spec = grid.spec();
    const double dx = spec.dx;
    const int nz = spec.resolution[2];
    const double zLo = spec.origin[2] + 0.5 * dx, zHi = spec.maxCorner()[2] - 0.5 * dx;
    const auto phiAt = [&](double z) { return grid.sampleLiquidPhi({probe[0], probe[1], z}); };
    const double z0 = std::clamp(probe[2], zLo, zHi);
    const double phi0 = phiAt(z0);
    const int direction = phi0 < 0 ? 1 : -1; // liquid: look up for air; air: look down for liquid
    // The interpolant is linear in z between cell-centre levels, so stepping from centre to centre
    // places the crossing exactly (half-voxel steps from the probe would cut across the kinks).
    const double g = (z0 - spec.origin[2]) / dx - 0.5; // continuous cell-centre index
    int k = direction > 0 ? int(std::floor(g)) + 1 : int(std::ceil(g)) - 1;
    double zPrev = z0, phiPrev = phi0;
    for (; k >= 0 && k < nz; k += direction) {
        const double z = spec.origin[2] + (k + 0.5) * dx;
        const double p = phiAt(z);
        if ((p < 0) != (phiPrev < 0)) {
            const double zc = zPrev + (z - zPrev) * phiPrev / (phiPrev - p);
            return zc - probe[2];
        }
        zPrev = z;
        phiPrev = p;
    }
    if (phi0 < 0) return zHi + 0.5 * dx - probe[2]; // liquid up to the lid
    return std::numeric_limits<double>::quiet_NaN();
}

} // namespace fabsim::surface
