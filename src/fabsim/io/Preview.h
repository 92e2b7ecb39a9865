/// @brief Shaded preview images of the liquid surface, the FAB material, the solids and the
/// container, by sphere tracing.
///
/// What is drawn, all inside the domain box (the closed container, docs/scene-format.md):
/// - the liquid: a signed distance (the simulation's cell-centred liquid phi while running, the
///   written `surface` level set when re-rendering a folder), Lambert + sky light + a Schlick
///   Fresnel term; where its surface lies on the FAB material it takes a green tint, so a moving
///   window or a source reads apart from the simulated water;
/// - the solids, by their exact signed distances;
/// - the container: a checkered floor (the domain bottom, 4 cells a square, filtered over each
///   pixel's footprint so that it does not alias into speckle), the far walls as faint panes and
///   the box's 12 edges as thin lines (the near edges faint over the liquid).
/// Units: metres. Threading: rows in parallel (TBB), no allocation per pixel.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/io/Png.h"

namespace fabsim::io {

struct Camera {
    Vec3d position{0, 0, 0};
    Vec3d target{0, 0, 0};
    double fovDegrees = 40.0; ///< vertical field of view
    bool automatic = true;    ///< automaticCamera() at fovDegrees (position and target unused)
};

struct PreviewSettings {
    int width = 640, height = 360;
    Camera camera;
};

/// What a preview shows, in the scene (z-up) frame. The pointers must outlive the render.
struct PreviewContent {
    GridSpec grid;                      ///< the domain box (container, floor) and the cell size dx
    const Shape* liquid = nullptr;      ///< all the liquid, FAB material included; null: none
    const Shape* fabMaterial = nullptr; ///< the FAB material alone (tinted); null: no FABs
    BoundaryList solids;
};

/// The camera for `Camera::automatic`: it looks at the domain box's centre along a fixed
/// three-quarter direction (from +x, -y, above) from the nearest distance at which all 8 corners
/// of the box are inside the view, with 4% of the image to spare on each side. The liquid never
/// leaves the box (a closed container), so no splash is cropped, and the camera is the same
/// every frame of a shot (it depends only on the domain, the image's aspect ratio and the
/// vertical field of view).
Camera automaticCamera(const GridSpec& grid, int width, int height, double fovDegrees = 40.0);

/// Where `xyz` appears in a width x height image from `camera`: (column, row) in pixels (0 at
/// the top-left corner, pixel centres at + 0.5) and the depth along the view direction (m; <= 0:
/// behind the camera, and then the column and row mean nothing).
Vec3d projectToImage(const Camera& camera, int width, int height, const Vec3d& xyz);

/// Signed distance of a cell-centred grid `phi` over `grid` (trilinear), as a Shape: the
/// simulation's liquid phi as the preview's liquid.
class CellCentredSdf final : public Shape {
public:
    CellCentredSdf(const GridSpec& grid, const Array3<double>& phi) : mGrid(grid), mPhi(phi) {}
    double signedDistance(const Vec3d& xyz) const override
    {
        return mPhi.sampleLinear(mGrid.worldToIndex(xyz) - Vec3d(0.5));
    }
    Aabb bounds() const override { return {mGrid.origin, mGrid.maxCorner()}; }

private:
    GridSpec mGrid;
    const Array3<double>& mPhi;
};

Image renderPreview(const PreviewContent& content, const PreviewSettings& settings);

} // namespace fabsim::io
