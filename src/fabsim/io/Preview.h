/// @brief Shaded preview images of the liquid surface and the solids, by sphere tracing.
///
/// The liquid is the simulation's own cell-centred signed distance (what the pressure solve
/// saw), the solids their exact signed distances. Lambert + sky light + a Schlick Fresnel term;
/// a checkered floor at the domain bottom for scale. Threading: rows in parallel (TBB).
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/io/Png.h"

namespace fabsim::io {

struct Camera {
    Vec3d position{0, 0, 0};
    Vec3d target{0, 0, 0};
    double fovDegrees = 40.0; ///< vertical field of view
    bool automatic = true;    ///< frame the domain from a three-quarter view
};

struct PreviewSettings {
    int width = 640, height = 360;
    Camera camera;
};

/// Camera looking at the domain centre from the front-left, above.
Camera automaticCamera(const GridSpec& spec);

Image renderPreview(const GridSpec& spec, const Array3<double>& liquidPhi, const BoundaryList& solids,
                    const PreviewSettings& settings);

} // namespace fabsim::io
