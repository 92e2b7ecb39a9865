/// @brief Geometric multigrid V-cycle as a CG preconditioner [McAdams, Sifakis & Teran 2010].
///
/// One V-cycle from a zero guess is the preconditioner M^-1 [McAdams et al. 2010, Sec. 3-4]:
/// - level 0 is the assembled matrix itself, ghost-fluid diagonal and face fractions included;
/// - coarsening by 2 per axis; a coarse cell is liquid (an unknown) if any of its 2x2x2
///   children is, otherwise it is outside the system (air and solid alike: what the boundary is
///   lives in the coarse coefficients);
/// - coarse matrices are the fine matrix summed over the children (the Galerkin product with
///   piecewise-constant prolongation) times 1/2: in the interior that is exactly the 7-point
///   rediscretisation at spacing 2 dx (coefficient 2^(d-2) = 2 for unit fine faces, what
///   trilinear Galerkin gives), while face fractions, ghost-fluid Dirichlet coefficients and
///   closed walls carry over as the sums of the children's, and a region with no Dirichlet
///   cell stays singular (constants) on every level, as on the fine one;
/// - prolongation is trilinear between cell centres (weights 3/4, 1/4 per axis) over the
///   coarse unknowns only, renormalised where a coarse neighbour is not an unknown (so a
///   constant is reproduced next to walls), and restriction is exactly its transpose;
/// - smoothing is red-black Gauss-Seidel (colour = parity of i + j + k), `sweeps` red-black
///   sweeps before the coarse correction and the same number black-red after, so the V-cycle
///   is a fixed symmetric operator; the interface band (rows with a Dirichlet neighbour or a
///   coarse cell that is not all liquid) gets `boundarySweeps` extra Gauss-Seidel sweeps on each
///   side [McAdams et al. 2010, Sec. 4];
/// - the coarsest level (at most `coarsestRows` unknowns) is solved directly (dense Cholesky;
///   a zero pivot, i.e. a singular block, contributes 0).
///
/// Threading: every sweep, residual and transfer is a parallel loop over rows that writes its
/// own row only, and nothing is summed across rows, so z does not depend on the thread count.
/// All buffers are sized in `setup`; `apply` allocates nothing.
#pragma once

#include "fabsim/solver/PoissonMatrix.h"

namespace fabsim::pressure {

struct MultigridParams {
    int sweeps = 2; ///< red-black Gauss-Seidel sweeps before and after the coarse correction (>= 1)
    /// Extra sweeps on the interface band, before and after [McAdams et al. 2010, Sec. 4]. Off:
    /// on the dam break they save at most one CG iteration and cost more than that
    /// (bench/RESULTS.md, issue #9).
    int boundarySweeps = 0;
    int coarsestRows = 256; ///< direct solve at or below this many unknowns
    int maxLevels = 16;
};

class MultigridPreconditioner final : public Preconditioner {
public:
    explicit MultigridPreconditioner(const MultigridParams& params = {}) : mParams(params) {}

    /// Builds the hierarchy. @note needs `A.resolution` and `A.cell` (buildSystem fills them).
    void setup(const PoissonMatrix& A) override;
    void apply(const std::vector<double>& r, std::vector<double>& z) override;

    /// Levels of the last setup (1 = the fine level solved directly).
    int levels() const { return mLevelCount; }
    /// Unknowns of level l of the last setup.
    std::size_t unknowns(int level) const { return mLevels[size_t(level)].A->size(); }
    const MultigridParams& params() const { return mParams; }
    void setParams(const MultigridParams& params) { mParams = params; }

private:
    /// A level's dense lattice padded past each side, 0 off the system: rows are fixed from
    /// setup to setup, so those cells are never written. The transfers read their neighbours
    /// there without row lookups or bounds tests; a cell off the system adds an exact 0.
    struct PaddedLattice {
        std::vector<double> values;
        std::array<size_t, 3> stride{0, 0, 0};
        /// Sized for `res` cells with one cell of padding below and `above` above, all 0.
        void reset(const std::array<int32_t, 3>& res, int above);
        /// Index of cell (i, j, k) of the grid.
        size_t index(const std::array<uint16_t, 3>& c) const
        {
            return size_t(c[0] + 1) + size_t(c[1] + 1) * stride[1] + size_t(c[2] + 1) * stride[2];
        }
    };
    struct Level {
        const PoissonMatrix* A = nullptr; ///< level 0: the caller's matrix; else `own`
        PoissonMatrix own;
        std::vector<int32_t> rowOfCell;        ///< dense over A->resolution, -1 outside the system
        std::vector<std::array<uint16_t, 3>> coord; ///< (i, j, k) of each row
        std::vector<int32_t> red, black;       ///< rows by colour (i + j + k even / odd)
        std::vector<int32_t> bandRed, bandBlack; ///< the interface band's rows by colour
        std::vector<double> invDiag;           ///< 0 where the diagonal is 0 (a lone closed cell)
        std::vector<double> invWeight;         ///< 1 / sum of the present trilinear weights (to level + 1)
        std::vector<double> x, b;
        /// x for the prolongation from this level (levels > 0; one cell of padding per side),
        /// and the weighted residual for the restriction to the next (one cell below, two above).
        PaddedLattice paddedX, paddedR;
    };

    void buildCoarse(const Level& fine, Level& coarse);
    void finishLevel(Level& level, bool hasCoarser);
    void factorCoarsest(const Level& level);
    void solveCoarsest(const std::vector<double>& b, std::vector<double>& x) const;
    void smooth(const Level& level, const std::vector<double>& b, std::vector<double>& x, bool pre) const;
    /// r = (b - A x) / W per row, the residual with the prolongation weights folded in, into
    /// `level.paddedR`.
    void residual(Level& level, const std::vector<double>& b, const std::vector<double>& x) const;
    void restrictResidual(const Level& fine, Level& coarse) const;
    void prolongAdd(Level& coarse, const Level& fine, std::vector<double>& xFine);

    MultigridParams mParams;
    std::vector<Level> mLevels; ///< grows, never shrinks: buffers are reused between solves
    int mLevelCount = 0;
    std::vector<double> mCholesky; ///< dense lower factor of the coarsest level, row-major
    std::vector<double> mCholeskyInvDiag;
    mutable std::vector<double> mCoarseWork;
};

} // namespace fabsim::pressure
