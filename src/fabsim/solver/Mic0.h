/// @brief Block MIC(0) preconditioner [Bridson 2008, Sec. 4.3.3, Fig. 4.2 and 4.3].
///
/// Modified incomplete Cholesky with tau = 0.97 and safety sigma = 0.25 [Bridson & Fedkiw
/// 2006]. To use both cores the unknowns are cut into the contiguous z-blocks of
/// `PoissonMatrix::blockStart` and MIC(0) is applied per block, ignoring the couplings between
/// blocks (block-Jacobi MIC). The blocks depend on the grid only, never on the thread count.
#pragma once

#include "fabsim/solver/PoissonMatrix.h"

namespace fabsim::pressure {

class Mic0Preconditioner final : public Preconditioner {
public:
    void setup(const PoissonMatrix& A) override;
    void apply(const std::vector<double>& r, std::vector<double>& z) override;

private:
    const PoissonMatrix* mA = nullptr;
    std::vector<double> mPrecon, mForward;
};

} // namespace fabsim::pressure
