/// @brief Solid/FAB rasterisation: node distances, face fractions and face velocities.
#include "fabsim/solver/Boundary.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/fab/FabBand.h"

#include <limits>

namespace fabsim::boundary {

namespace {

constexpr double kFar = 1e30;

/// Area fraction of a triangle where the linear interpolant of (a, b, c) is negative.
double triangleFractionInside(double a, double b, double c)
{
    const int negatives = (a < 0) + (b < 0) + (c < 0);
    if (negatives == 0) return 0.0;
    if (negatives == 3) return 1.0;
    // Sort so that the lone vertex (the one with the sign of the minority) comes first.
    if (negatives == 1) {
        if (b < 0) std::swap(a, b);
        else if (c < 0) std::swap(a, c);
        return a * a / ((a - b) * (a - c));
    }
    if (b >= 0) std::swap(a, b);
    else if (c >= 0) std::swap(a, c);
    return 1.0 - a * a / ((a - b) * (a - c));
}

/// Node index range [lo, hi) that can see boundary `b` within `band` metres.
void nodeRange(const GridSpec& spec, const Aabb& bounds, double band, Vec3i& lo, Vec3i& hi)
{
    const Vec3i n = spec.nodeResolution();
    for (int a = 0; a < 3; ++a) {
        const double mn = (bounds.min[a] - band - spec.origin[a]) / spec.dx;
        const double mx = (bounds.max[a] + band - spec.origin[a]) / spec.dx;
        lo[a] = std::isfinite(mn) ? std::clamp(int(std::floor(mn)), 0, n[a]) : 0;
        hi[a] = std::isfinite(mx) ? std::clamp(int(std::ceil(mx)) + 1, 0, n[a]) : n[a];
    }
}

} // namespace

double areaFractionInside(double p00, double p10, double p01, double p11)
{
    const double pc = 0.25 * (p00 + p10 + p01 + p11);
    return 0.25 * (triangleFractionInside(p00, p10, pc) + triangleFractionInside(p10, p11, pc) +
                   triangleFractionInside(p11, p01, pc) + triangleFractionInside(p01, p00, pc));
}

namespace {

/// Memories sized for this grid's face layers (another grid's are forgotten).
void sizeMemories(std::span<const BoundarySamples> samples, const MacGrid& grid)
{
    const GridSpec& spec = grid.spec();
    for (const BoundarySamples& sample : samples) {
        if (!sample.memory) continue;
        FaceVelocityMemory& memory = *sample.memory;
        if (memory.spec != spec) {
            memory = {};
            memory.spec = spec;
        }
        for (int axis = 0; axis < 3; ++axis) {
            const size_t layers = size_t(grid.openFraction()[axis].size()[2]);
            memory.closed.layers[size_t(axis)].resize(layers);
            memory.cut.layers[size_t(axis)].resize(layers);
        }
    }
}

/// A layer's scratch for `faceVelocities`, reused across its boundaries.
struct FaceBatch {
    std::vector<Vec3d> vs, missing, early;
    std::vector<double> earlyAxis;
    std::vector<size_t> missingAt;
};

/// One component of the grid's boundary velocity, held over a box of faces
/// (MacGrid::boundaryVelocityCells): rows and faces by their grid coordinates.
struct BoxedFaces {
    double* data = nullptr; ///< null: the scene has no boundary velocity
    Vec3i lo{0}, size{0};
    BoxedFaces() = default;
    BoxedFaces(MacGrid& grid, int axis)
    {
        if (!grid.boundaryVelocity()[axis].count()) return;
        data = grid.boundaryVelocity()[axis].data();
        lo = grid.boundaryVelocityCells().lo; // the faces' low corner is the cells
        size = grid.boundaryVelocity()[axis].size();
    }
    /// Row (j, k), from face lo[0]: face i of it is [i - lo[0]].
    double* row(int j, int k) const
    {
        return data ? data + size_t(size[0]) * (size_t(j - lo[1]) + size_t(size[1]) * size_t(k - lo[2])) : nullptr;
    }
    double& at(const Vec3i& f) const { return row(f[1], f[2])[f[0] - lo[0]]; }
};

/// The `axis` components of `field`'s velocities at face centres `xs` (faces `faces`, ascending,
/// of one z-layer) into `out`: through `kept` (a memory's list for this layer, at instant
/// `keptTime`, or null) the step-mean velocity (early + late) / 2 takes the early values the
/// last step left at this instant and keeps the late ones for the next; without a memory,
/// `velocities`. The same values either way (BoundaryField::velocitiesAt).
void faceVelocities(const BoundaryField& field, int axis, std::span<const size_t> faces, std::span<const Vec3d> xs,
                    double keptTime, std::vector<std::pair<size_t, double>>* kept, FaceBatch& w, std::span<double> out)
{
    w.vs.resize(xs.size());
    if (!kept || !field.velocitiesAt(false, xs, w.vs)) {
        field.velocities(xs, w.vs);
        if (kept) kept->clear();
        for (size_t m = 0; m < xs.size(); ++m) out[m] = w.vs[m][axis];
        return;
    }
    // The later instant's velocities are in vs; the earlier ones from the memory where the last
    // step left them at this instant, else asked now.
    const bool fresh = keptTime == field.earlyTime();
    w.earlyAxis.assign(xs.size(), 0.0);
    w.missing.clear();
    w.missingAt.clear();
    size_t r = 0;
    for (size_t m = 0; m < faces.size(); ++m) {
        if (fresh)
            while (r < kept->size() && (*kept)[r].first < faces[m]) ++r;
        if (fresh && r < kept->size() && (*kept)[r].first == faces[m]) w.earlyAxis[m] = (*kept)[r].second;
        else {
            w.missing.push_back(xs[m]);
            w.missingAt.push_back(m);
        }
    }
    if (!w.missing.empty()) {
        w.early.resize(w.missing.size());
        field.velocitiesAt(true, w.missing, w.early);
        for (size_t q = 0; q < w.missing.size(); ++q) w.earlyAxis[w.missingAt[q]] = w.early[q][axis];
    }
    kept->clear();
    for (size_t m = 0; m < faces.size(); ++m) {
        out[m] = (w.earlyAxis[m] + w.vs[m][axis]) * 0.5; // FabBoundary::velocities, per component
        kept->emplace_back(faces[m], w.vs[m][axis]);
    }
}

/// The velocities of one z-layer's faces `faces` (ascending) of one kind (`kind`: the closed or
/// the cut faces of a memory), each asked of its boundary `owners[f]`, a boundary at a time,
/// through that boundary's memory.
void layerVelocities(const BoundaryList& boundaries, std::span<const BoundarySamples> samples, const GridSpec& spec,
                     const Array3<float>& open, int axis, int k, FaceVelocityMemory::Faces FaceVelocityMemory::*kind,
                     std::span<const size_t> faces, std::span<const int16_t> owners, const BoxedFaces& ub)
{
    std::vector<size_t> mine;
    std::vector<Vec3d> xs;
    std::vector<double> out;
    FaceBatch w;
    for (size_t b = 0; b < boundaries.size(); ++b) {
        FaceVelocityMemory::Faces* memory = samples.empty() || !samples[b].memory ? nullptr : &(samples[b].memory->*kind);
        std::vector<std::pair<size_t, double>>* kept = memory ? &memory->layers[size_t(axis)][size_t(k)] : nullptr;
        Vec3d uniform;
        if (boundaries[b]->uniformVelocity(uniform)) { // no point to ask, nothing to keep
            if (kept) kept->clear();
            for (size_t f = 0; f < faces.size(); ++f)
                if (owners[f] == int16_t(b)) ub.at(open.coordinates(faces[f])) = uniform[axis];
            continue;
        }
        mine.clear();
        xs.clear();
        for (size_t f = 0; f < faces.size(); ++f)
            if (owners[f] == int16_t(b)) {
                mine.push_back(faces[f]);
                const Vec3i ijk = open.coordinates(faces[f]);
                xs.push_back(spec.faceCenter(axis, ijk[0], ijk[1], ijk[2]));
            }
        if (xs.empty()) {
            if (kept) kept->clear();
            continue;
        }
        out.resize(xs.size());
        faceVelocities(*boundaries[b], axis, mine, xs, memory ? memory->time : 0.0, kept, w, out);
        for (size_t m = 0; m < mine.size(); ++m) ub.at(open.coordinates(mine[m])) = out[m];
    }
}

/// The cells either side of the row (j, k) of `axis` faces, through pointers into `closer`: face
/// (i, j, k)'s upper cell is cell (i, j, k), its lower one a step down along `axis`; their
/// closer, or -1 where the cell does not exist (past a domain wall).
class FaceRowCells {
public:
    FaceRowCells(const Array3<int16_t>& closer, int axis, int j, int k) : mAxis(axis)
    {
        const Vec3i res = closer.size();
        mStep = closer.strides()[axis];
        mUpperRow = j < res[1] && k < res[2];
        mLowerRow = axis == 0 || (axis == 1 ? j > 0 : k > 0);
        mUpperCount = res[0];
        // A row of faces past the last cells along y or z has only lower cells: the pointer is
        // then the row one step past the lower cells', never read.
        const size_t lowerRow = closer.index(0, std::min(j, res[1] - 1), std::min(k, res[2] - 1));
        mUpper = closer.data() + (mUpperRow ? lowerRow : lowerRow + mStep);
    }
    /// Face i's upper and lower cells' closer (-1 where the cell does not exist).
    int16_t upper(int i) const { return mUpperRow && i < mUpperCount ? mUpper[i] : int16_t(-1); }
    int16_t lower(int i) const { return mLowerRow && (mAxis != 0 || i > 0) ? mUpper[ptrdiff_t(i) - ptrdiff_t(mStep)] : int16_t(-1); }

private:
    const int16_t* mUpper;
    size_t mStep;
    int mAxis, mUpperCount;
    bool mUpperRow, mLowerRow;
};

/// The closed faces' pass over one face row (prescribeClosedCells), which `rasterize` runs in
/// its own sweep: face i of the row touches a cell a boundary closes (`cells`). Such a face is
/// closed and carries its owner's velocity (the lower cell's closer, else the upper's): 0
/// between two cells deeper than `deep` inside one owner by its sampled centre distances
/// (`centresOf`, null where a boundary has none), which nothing reads; the others are appended
/// to (faces, owners) to be asked. False where face i touches no closed cell (nothing is written).
class ClosedFaceRow {
public:
    ClosedFaceRow(const FaceRowCells& cells, std::span<const fab::FabBand* const> centresOf, double deep, float* open,
                  uint8_t* prescribed, double* ub, int ubFirst, size_t row, int axis, int j, int k)
        : mCells(cells), mCentresOf(centresOf), mDeep(deep), mOpen(open), mPrescribed(prescribed), mUb(ub),
          mUbFirst(ubFirst), mRow(row), mAxis(axis), mJ(j), mK(k)
    {
    }
    bool close(int i, std::vector<size_t>& faces, std::vector<int16_t>& owners) const
    {
        const int16_t a = mCells.lower(i), c = mCells.upper(i);
        const int16_t owner = a >= 0 ? a : c;
        if (owner < 0) return false;
        mOpen[i] = 0.0f;
        mPrescribed[i] = 1;
        const fab::FabBand* centres = mCentresOf[size_t(owner)];
        // Both cells exist here: face (i, j, k)'s upper cell is cell (i, j, k), its lower one a
        // step down along the axis.
        if (centres && a == owner && c == owner && lowerCellValue(*centres, i) < -mDeep && (*centres)(i, mJ, mK) < -mDeep) {
            mUb[i - mUbFirst] = 0.0; // deep inside: nothing reads it
            return true;
        }
        faces.push_back(mRow + size_t(i));
        owners.push_back(owner);
        return true;
    }

private:
    double lowerCellValue(const fab::FabBand& centres, int i) const
    {
        int c[3] = {i, mJ, mK};
        --c[mAxis];
        return centres(c[0], c[1], c[2]);
    }

    const FaceRowCells& mCells;
    std::span<const fab::FabBand* const> mCentresOf;
    double mDeep;
    float* mOpen;
    uint8_t* mPrescribed;
    double* mUb; ///< the row's boundary velocities from face mUbFirst
    int mUbFirst;
    size_t mRow;
    int mAxis, mJ, mK;
};

/// Each boundary's sampled centre distances, or null (looked up once, not per face).
std::vector<const fab::FabBand*> sampledCentres(const BoundaryList& boundaries, std::span<const BoundarySamples> samples)
{
    std::vector<const fab::FabBand*> centresOf(boundaries.size(), nullptr);
    for (size_t b = 0; b < samples.size() && b < boundaries.size(); ++b) centresOf[b] = samples[b].centres;
    return centresOf;
}

bool anyClosesCells(const BoundaryList& boundaries)
{
    for (const auto& b : boundaries)
        if (b->closesCells()) return true;
    return false;
}

/// The boundaries' distances at the grid's nodes (min over them) and which boundary a node
/// belongs to, so face velocities come from the right object: the first in the list that
/// contains it (solids, then FABs in scene order: the overlap rule of fab/Fab.h), else the
/// nearest. Over the whole grid: `solid_phi()` reads it everywhere.
void rasterizeCorners(const BoundaryList& boundaries, std::span<const BoundarySamples> samples, MacGrid& grid)
{
    const GridSpec& spec = grid.spec();
    Array3<double>& phi = grid.solidPhi();
    Array3<int16_t>& owner = grid.solidOwner();
    phi.fill(kFar);
    owner.fill(-1);
    for (size_t b = 0; b < boundaries.size(); ++b) {
        const BoundaryField& field = *boundaries[b];
        const fab::FabBand* sampled = samples.empty() ? nullptr : samples[b].nodes;
        Vec3i lo, hi;
        nodeRange(spec, field.bounds(), 3.0 * spec.dx, lo, hi);
        if (lo[0] >= hi[0] || lo[1] >= hi[1] || lo[2] >= hi[2]) continue;
        tbb::parallel_for(tbb::blocked_range<int>(lo[2], hi[2], 1), [&](const tbb::blocked_range<int>& r) {
            std::vector<double> values(sampled ? size_t(hi[0] - lo[0]) : 0); // a row of the band's
            for (int k = r.begin(); k != r.end(); ++k)
                for (int j = lo[1]; j < hi[1]; ++j) {
                    const size_t row = phi.index(0, j, k);
                    double* p = phi.data() + row;
                    int16_t* o = owner.data() + row;
                    if (sampled) sampled->readRow(j, k, lo[0], hi[0], values.data());
                    for (int i = lo[0]; i < hi[0]; ++i) {
                        const double d = sampled ? values[size_t(i - lo[0])] : field.signedDistance(spec.node(i, j, k));
                        if (d < p[i]) {
                            if (p[i] >= 0.0) o[i] = int16_t(b); // no earlier one contains it
                            p[i] = d;
                        }
                    }
                }
        });
    }
}

/// A memory's layers of `axis` faces that `faces` leaves out are forgotten: their faces are
/// asked afresh when the region next holds them.
void forgetLayersOutside(std::span<const BoundarySamples> samples, int axis, const CellBox& faces)
{
    for (const BoundarySamples& sample : samples) {
        if (!sample.memory) continue;
        for (FaceVelocityMemory::Faces* kind : {&sample.memory->cut, &sample.memory->closed}) {
            auto& layers = kind->layers[size_t(axis)];
            for (size_t k = 0; k < layers.size(); ++k)
                if (int(k) < faces.lo[2] || int(k) >= faces.hi[2]) layers[k].clear();
        }
    }
}

/// What one sweep over a layer of `axis` faces reads (rasterize).
struct FaceSweep {
    const BoundaryList& boundaries;
    std::span<const BoundarySamples> samples;
    const GridSpec& spec;
    const Array3<int16_t>& closer;
    std::span<const fab::FabBand* const> centresOf;
    const Array3<double>& phi;
    const Array3<int16_t>& owner;
    int axis;
    CellBox faces;
    bool closing;
    size_t cornerOffset[4]; ///< a face's four corners, as offsets from its first node (the node of its own index)
};

/// Layer k of a sweep: closes the faces of closed cells with their owner's velocity (as
/// prescribeClosedCells) and cuts the others by their corners' distances, asking each cut face's
/// nearest boundary for its velocity. A row at a time, through pointers: the face's cells either
/// side and its corners are fixed offsets. The layer's faces are asked a boundary at a time
/// after the layer (ascending).
void sweepFaceLayer(const FaceSweep& w, int k, Array3<float>& open, Array3<uint8_t>& prescribed, const BoxedFaces& boxed)
{
    const double dx = w.spec.dx, deep = kPrescribedDepth * dx;
    std::vector<size_t> cut, closedFaces;
    std::vector<int16_t> cutOwner, closedOwner;
    for (int j = w.faces.lo[1]; j < w.faces.hi[1]; ++j) {
        const size_t row = open.index(0, j, k), firstNode = w.phi.index(0, j, k);
        const double* corners = w.phi.data() + firstNode;
        const int16_t* owners = w.owner.data() + firstNode;
        uint8_t* prescribedRow = prescribed.data() + row;
        const bool wallRow = (w.axis == 1 && (j == 0 || j == w.spec.resolution[1])) ||
                             (w.axis == 2 && (k == 0 || k == w.spec.resolution[2]));
        const FaceRowCells cells(w.closer, w.axis, j, k);
        double* const ub = boxed.row(j, k); // from face boxed.lo[0]: the region's first
        const int first = boxed.lo[0];
        const ClosedFaceRow closedRow(cells, w.centresOf, deep, open.data() + row, prescribedRow, ub, first, row, w.axis, j, k);
        for (int i = w.faces.lo[0]; i < w.faces.hi[0]; ++i) {
            // Touches a closed cell (a domain wall's face too): closed, the owner's velocity.
            if (closedRow.close(i, closedFaces, closedOwner)) continue;
            prescribedRow[i] = 0;
            const size_t idx = row + size_t(i);
            if (wallRow || (w.axis == 0 && (i == 0 || i == w.spec.resolution[0]))) {
                open[idx] = 0.0; // closed domain wall
                if (ub) ub[i - first] = 0.0;
                continue;
            }
            double corner[4];
            int nearest = -1;
            double nearestPhi = std::numeric_limits<double>::infinity();
            for (int c = 0; c < 4; ++c) {
                corner[c] = corners[size_t(i) + w.cornerOffset[c]];
                if (corner[c] < nearestPhi) {
                    nearestPhi = corner[c];
                    nearest = owners[size_t(i) + w.cornerOffset[c]];
                }
            }
            if (nearestPhi >= dx) {
                open[idx] = 1.0;
                if (ub) ub[i - first] = 0.0;
                continue;
            }
            open[idx] = float(1.0 - areaFractionInside(corner[0], corner[1], corner[2], corner[3]));
            ub[i - first] = 0.0; // nearestPhi < dx: some boundary exists, so ub does
            if (nearest >= 0) {
                cut.push_back(idx);
                cutOwner.push_back(int16_t(nearest));
            }
        }
    }
    if (boxed.data) layerVelocities(w.boundaries, w.samples, w.spec, open, w.axis, k, &FaceVelocityMemory::cut, cut, cutOwner, boxed);
    if (w.closing)
        layerVelocities(w.boundaries, w.samples, w.spec, open, w.axis, k, &FaceVelocityMemory::closed, closedFaces,
                        closedOwner, boxed);
}

} // namespace

void rasterize(const BoundaryList& boundaries, MacGrid& grid, StageTimes* times, std::span<const BoundarySamples> samples,
               const CellBox* region)
{
    ScopedStageTimer timer(times, Stage::Boundary);
    const GridSpec& spec = grid.spec();
    const CellBox cells = region ? region->clipped(spec.resolution) : CellBox::whole(spec.resolution);
    grid.setBoundaryRegion(cells);
    // Without boundaries every boundary velocity is zero and the field stays empty (a face field
    // of doubles less between steps; readers take an empty field as zero).
    // With them it is held over the region's faces only, each of which the sweep below writes.
    const bool none = boundaries.empty();
    grid.setBoundaryVelocityCells(none ? CellBox() : cells);
    rasterizeCorners(boundaries, samples, grid);

    // Cells a FAB closes first: their faces get the FAB's velocity below, so the fractional pass
    // skips them (each face's velocity is sampled once; a wave FAB inverts its map per sample).
    // One sweep over the faces closes those of closed cells (as prescribeClosedCells) and cuts
    // the others: two sweeps over the grid's faces were most of this stage in a window whose
    // FAB covers the domain (bench/RESULTS.md, issue #9).
    // A face of the region reads the cells either side: the region grown by one.
    const CellBox sides = cells.grown(1, spec.resolution);
    const Array3<int16_t> closer = closedCells(boundaries, spec, samples, &sides);
    const std::vector<const fab::FabBand*> centresOf = sampledCentres(boundaries, samples);
    const bool closing = anyClosesCells(boundaries);
    sizeMemories(samples, grid);
    const Vec3<size_t> nodeStride = grid.solidPhi().strides();
    for (int axis = 0; axis < 3; ++axis) {
        FaceSweep sweep{boundaries, samples, spec, closer, centresOf, grid.solidPhi(), grid.solidOwner(), axis,
                        cells.faces(axis), closing, {}};
        const int b1 = (axis + 1) % 3, b2 = (axis + 2) % 3;
        for (int c = 0; c < 4; ++c) sweep.cornerOffset[c] = (c & 1) * nodeStride[b1] + ((c >> 1) & 1) * nodeStride[b2];
        forgetLayersOutside(samples, axis, sweep.faces);
        Array3<float>& open = grid.openFraction()[axis];
        Array3<uint8_t>& prescribed = grid.prescribed()[axis];
        const BoxedFaces ub(grid, axis);
        parallelForLayers(sweep.faces.lo[2], sweep.faces.hi[2], [&](int k) { sweepFaceLayer(sweep, k, open, prescribed, ub); });
    }
    for (size_t b = 0; b < samples.size(); ++b) {
        if (!samples[b].memory) continue;
        samples[b].memory->cut.time = boundaries[b]->lateTime();
        if (closing) samples[b].memory->closed.time = boundaries[b]->lateTime();
    }
}

Array3<int16_t> closedCells(const BoundaryList& boundaries, const GridSpec& spec, std::span<const BoundarySamples> samples,
                            const CellBox* within)
{
    // Cells whose centre lies inside a cell-closing boundary (a FAB) are boundary cells [SS17
    // Sec. 4.1]; the first such boundary in the list owns the cell.
    Array3<int16_t> closer(spec.resolution, -1);
    const CellBox box = within ? within->clipped(spec.resolution) : CellBox::whole(spec.resolution);
    for (size_t b = 0; b < boundaries.size(); ++b) {
        if (!boundaries[b]->closesCells()) continue;
        const BoundaryField& field = *boundaries[b];
        const fab::FabBand* sampled = samples.empty() ? nullptr : samples[b].centres;
        parallelForLayers(box.lo[2], box.hi[2], [&](int k) {
            std::vector<double> values(sampled ? size_t(box.hi[0] - box.lo[0]) : 0); // a row of the band's
            for (int j = box.lo[1]; j < box.hi[1]; ++j) {
                const size_t row = closer.index(0, j, k);
                int16_t* c = closer.data() + row;
                if (sampled) sampled->readRow(j, k, box.lo[0], box.hi[0], values.data());
                for (int i = box.lo[0]; i < box.hi[0]; ++i)
                    if (c[i] < 0 && (sampled ? values[size_t(i - box.lo[0])] : field.signedDistance(spec.cellCenter(i, j, k))) < 0.0)
                        c[i] = int16_t(b);
            }
        });
    }
    return closer;
}

void prescribeClosedCells(const BoundaryList& boundaries, const Array3<int16_t>& closer, MacGrid& grid,
                          std::span<const BoundarySamples> samples)
{
    // Every face a closed cell touches is closed and carries that boundary's velocity.
    const GridSpec& spec = grid.spec();
    for (int axis = 0; axis < 3; ++axis) grid.prescribed()[axis].fill(0);
    if (!anyClosesCells(boundaries)) return;
    const double deep = kPrescribedDepth * spec.dx;
    sizeMemories(samples, grid); // a layer per z-layer of each face grid; another grid forgets them
    const std::vector<const fab::FabBand*> centresOf = sampledCentres(boundaries, samples);
    // Its closed faces may lie anywhere: the whole grid, the values of the faces it does not
    // close kept from the last rasterisation's region.
    grid.setBoundaryVelocityCells(CellBox::whole(spec.resolution), true);
    for (int axis = 0; axis < 3; ++axis) {
        Array3<float>& open = grid.openFraction()[axis];
        const BoxedFaces ub(grid, axis);
        Array3<uint8_t>& prescribed = grid.prescribed()[axis];
        const Vec3i n = open.size();
        parallelForLayers(n[2], [&](int k) {
            // The layer's closed faces, then their velocities a boundary at a time.
            std::vector<size_t> faces;
            std::vector<int16_t> owners;
            for (int j = 0; j < n[1]; ++j) {
                const FaceRowCells cells(closer, axis, j, k);
                const size_t row = open.index(0, j, k);
                const ClosedFaceRow closedRow(cells, centresOf, deep, open.data() + row, prescribed.data() + row,
                                              ub.row(j, k), 0, row, axis, j, k);
                for (int i = 0; i < n[0]; ++i) closedRow.close(i, faces, owners);
            }
            layerVelocities(boundaries, samples, spec, open, axis, k, &FaceVelocityMemory::closed, faces, owners, ub);
        });
    }
    for (size_t b = 0; b < samples.size(); ++b)
        if (samples[b].memory) samples[b].memory->closed.time = boundaries[b]->lateTime();
}

} // namespace fabsim::boundary
