/// @brief The 7-point pressure Poisson matrix and the interface of its CG preconditioners.
///
/// The matrix is stored over its unknown rows only (liquid cells with an open face) with the
/// grid geometry that a geometric preconditioner needs: the box of cells the rows live on and
/// the cell of each row. Assembled by `projection::buildSystem` (Projection.h).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fabsim::pressure {

/// Symmetric positive-(semi)definite 7-point matrix in natural (x fastest, z slowest) ordering.
/// @note A liquid region with no Dirichlet cell (no air, no released cell next to it) is a
/// singular block whose null space is the constants on it; CG converges on it when the
/// right-hand side sums to zero there (the discrete divergence theorem of a closed box).
struct PoissonMatrix {
    std::vector<double> diag;
    std::vector<std::array<double, 3>> plus;      ///< coefficient to the +axis neighbour (<= 0)
    std::vector<std::array<int32_t, 3>> plusRow;  ///< row of the +axis neighbour, -1 if none
    std::vector<std::array<int32_t, 3>> minusRow; ///< row of the -axis neighbour, -1 if none
    std::vector<int32_t> blockStart;              ///< MIC(0) blocks, ends with size()
    /// The box of cells the rows live on, from the grid's first cell (projection::buildSystem:
    /// to the unknowns' last on each axis), and each row's linear index i + nx (j + ny k) in it,
    /// increasing.
    std::array<int32_t, 3> resolution{0, 0, 0};
    std::vector<int32_t> cell;

    std::size_t size() const { return diag.size(); }
    /// n rows without couplings (cells zero); `resolution` and `blockStart` are the caller's.
    void resize(std::size_t n);
    void multiply(const std::vector<double>& x, std::vector<double>& y) const;
};

/// z = M^-1 r for a fixed symmetric positive-definite M that approximates A, so that CG stays
/// valid: the same operator at every iteration and at any thread count.
class Preconditioner {
public:
    virtual ~Preconditioner() = default;
    /// Prepares M for A (once per matrix); A must outlive the `apply` calls that follow.
    virtual void setup(const PoissonMatrix& A) = 0;
    /// Runs once per CG iteration: allocates nothing.
    virtual void apply(const std::vector<double>& r, std::vector<double>& z) = 0;
};

} // namespace fabsim::pressure
