/// @brief Rasterise boundaries (kinematic solids, FABs) onto the MAC grid for the projection.
///
/// Fills `solidPhi` at cell corners (the minimum over all boundaries), the open face fraction
/// [Batty, Bertails & Bridson 2007, Sec. 3] from those corners, and the boundary velocity at each
/// covered face, taken from the boundary closest to the face. The domain box itself is a closed
/// wall: its outer faces are fully closed with zero velocity.
///
/// Threading: nodes and faces are filled in parallel over z-layers; the velocities of the faces a
/// boundary closes or cuts are asked for a layer at a time (BoundaryField::velocities).
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Timing.h"

#include <array>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace fabsim::fab {
class FabBand;
}

namespace fabsim::boundary {

/// Fraction of the unit square where the bilinear-ish interpolant of the corner values is
/// negative, from four triangles around the centre (exact for linear fields). Corners in
/// order (0,0), (1,0), (0,1), (1,1).
double areaFractionInside(double p00, double p10, double p01, double p11);

/// A boundary's distances already sampled on the grid's nodes and cell centres (a FAB's bands,
/// fab/FabBand.h: exact within their width of its surface, the sign exact beyond, and
/// interpolated far from the water), so that rasterising does not query it again; null members
/// are queried.
struct BoundarySamples;

/// What the closed and cut faces of a boundary whose velocity is a mean over a step
/// (BoundaryField::velocitiesAt) read at the step's later instant: per axis and z-layer, the
/// faces (linear index, ascending) and their velocity component then. The next step, whose
/// earlier instant that is, takes those faces' earlier velocities from here instead of asking
/// the boundary again (a wave FAB's faces ask its ocean; bit-identical either way).
struct FaceVelocityMemory {
    /// One kind of faces: per axis and z-layer, (face, velocity component), and their instant.
    struct Faces {
        double time = std::numeric_limits<double>::quiet_NaN();
        std::array<std::vector<std::vector<std::pair<size_t, double>>>, 3> layers;
    };
    GridSpec spec; ///< the grid they are on (another one forgets them)
    Faces closed;  ///< the faces of closed cells (rasterize, or prescribeClosedCells alone)
    /// The faces the boundary only cuts (fractional faces next to its zero level, which take the
    /// velocity of the boundary nearest them; `rasterize`). Their own instant: the closed faces'
    /// pass may run alone.
    Faces cut;
};

struct BoundarySamples {
    const fab::FabBand* nodes = nullptr;   ///< on the grid's nodes
    const fab::FabBand* centres = nullptr; ///< on its cell centres
    FaceVelocityMemory* memory = nullptr; ///< read and rewritten by `rasterize`; null: none
};

/// `samples`: empty, or one entry per boundary. `region` (null: the whole grid): the cells whose
/// faces are rasterised; the others keep their open fractions and prescribed flags, the grid
/// holds the boundary velocity over the region's faces only (MacGrid::boundaryVelocityCells), and
/// it records the region (MacGrid::boundaryRegion). The corners' distances and owners are set over
/// the whole grid.
void rasterize(const BoundaryList& boundaries, MacGrid& grid, StageTimes* times = nullptr,
               std::span<const BoundarySamples> samples = {}, const CellBox* region = nullptr);

/// The cells whose centre is inside a cell-closing boundary: the index of the first such
/// boundary, -1 elsewhere (and outside `within`, when given).
Array3<int16_t> closedCells(const BoundaryList& boundaries, const GridSpec& spec,
                            std::span<const BoundarySamples> samples = {}, const CellBox* within = nullptr);
/// Close every face of `closer`'s cells with their owner's velocity (`rasterize` calls
/// `closedCells` and closes the same faces in its own sweep).
/// With `samples`, a face between two cells more than kPrescribedDepth inside its owner (by the
/// sampled centre distances) gets velocity 0 instead of a query: no stage reads it (the
/// projection reads faces next to simulated cells, the grid-to-particle transfer and the written
/// `vel` grid at most 2 cells into a FAB).
void prescribeClosedCells(const BoundaryList& boundaries, const Array3<int16_t>& closer, MacGrid& grid,
                          std::span<const BoundarySamples> samples = {});
/// Depth inside a FAB, in cells, beyond which closed faces carry no velocity.
constexpr double kPrescribedDepth = 3.0;

} // namespace fabsim::boundary
