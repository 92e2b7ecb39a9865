/// @brief Direct summation of a spectral ocean's components (ocean-waves.md Sec. 2.5), the
/// oracle the FFT fields are compared against (O3), and small helpers of the spectral tests.
#pragma once

#include "fabsim/ocean/DepthLayers.h"
#include "fabsim/ocean/SpectralOcean.h"

#include <cmath>
#include <complex>
#include <vector>

namespace fabsim::ocean::testing {

/// Displacement X - l, velocity and d(X - l)/dh at label l by O(components) summation: each
/// component adds 2 Re(m h0 e^{i(k.x0 - omega t)}) with the multiplier m of its field.
struct DirectSample {
    Vec3d displacement, velocity, depthDerivative;
};

inline DirectSample directSum(const std::vector<SpectralComponent>& components, const Vec3d& l, double t, double depth)
{
    DirectSample r;
    const std::complex<double> i1(0.0, 1.0);
    for (const SpectralComponent& c : components) {
        const double k = std::hypot(c.kx, c.ky), ux = c.kx / k, uy = c.ky / k;
        double cf, sf;
        depthFactors(k, l[2], depth, cf, sf);
        const std::complex<double> e = c.h0 * std::exp(i1 * (c.kx * l[0] + c.ky * l[1] - c.omega * t));
        r.displacement += Vec3d(2 * std::real(i1 * ux * cf * e), 2 * std::real(i1 * uy * cf * e), 2 * std::real(sf * e));
        r.velocity += Vec3d(2 * std::real(c.omega * ux * cf * e), 2 * std::real(c.omega * uy * cf * e),
                            2 * std::real(-i1 * c.omega * sf * e));
        r.depthDerivative += Vec3d(2 * std::real(i1 * ux * k * sf * e), 2 * std::real(i1 * uy * k * sf * e),
                                   2 * std::real(k * cf * e));
    }
    return r;
}

/// One spectral line h0 = (a / 2) e^{i phase} at lattice index (n, m) >= 0 of an N x N tile.
inline std::vector<std::complex<double>> singleLine(int resolution, int n, int m, double amplitude, double phase)
{
    std::vector<std::complex<double>> h0(size_t(resolution) * resolution, 0.0);
    h0[size_t(m) * resolution + n] = 0.5 * amplitude * std::exp(std::complex<double>(0.0, phase));
    return h0;
}

} // namespace fabsim::ocean::testing
