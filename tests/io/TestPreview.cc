/// @brief Preview images: the automatic camera frames the whole container, the container's
/// walls and edges show, FAB material is tinted apart from simulated water, and the floor does
/// not speckle. Scenes are analytic shapes (no simulation) in small images, so each test takes
/// well under a second.
#include "fabsim/io/Preview.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace fabsim;

namespace {

GridSpec domain(const Vec3d& size, double dx)
{
    GridSpec g;
    g.dx = dx;
    g.resolution = Vec3i(int(std::lround(size[0] / dx)), int(std::lround(size[1] / dx)), int(std::lround(size[2] / dx)));
    return g;
}

io::Image render(const GridSpec& grid, const Shape* liquid, const Shape* fab, int width, int height,
                 const io::Camera& camera = {})
{
    io::PreviewContent content;
    content.grid = grid;
    content.liquid = liquid;
    content.fabMaterial = fab;
    io::PreviewSettings settings;
    settings.width = width;
    settings.height = height;
    settings.camera = camera;
    return io::renderPreview(content, settings);
}

const uint8_t* pixel(const io::Image& img, int x, int y) { return &img.rgb[(size_t(y) * img.width + x) * 3]; }

double luma(const io::Image& img, int x, int y)
{
    const uint8_t* p = pixel(img, x, y);
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
}

bool differs(const io::Image& a, const io::Image& b, int x, int y)
{
    const uint8_t *p = pixel(a, x, y), *q = pixel(b, x, y);
    return p[0] != q[0] || p[1] != q[1] || p[2] != q[2];
}

/// The fraction of pixels brighter than all 8 neighbours, or darker than all 8, by more than
/// `levels` of luma: isolated dots (speckle). Edges and silhouettes do not count: a pixel on an
/// edge has neighbours on its own side.
double speckleFraction(const io::Image& img, double levels)
{
    long isolated = 0;
    for (int y = 1; y + 1 < img.height; ++y)
        for (int x = 1; x + 1 < img.width; ++x) {
            const double c = luma(img, x, y);
            bool brighter = true, darker = true;
            for (int n = 0; n < 9; ++n) {
                if (n == 4) continue;
                const double d = c - luma(img, x + n % 3 - 1, y + n / 3 - 1);
                brighter = brighter && d > levels;
                darker = darker && d < -levels;
            }
            isolated += brighter || darker;
        }
    return double(isolated) / (double(img.width - 2) * (img.height - 2));
}

io::Camera automatic(const GridSpec& g, int w, int h) { return io::automaticCamera(g, w, h); }

} // namespace

TEST(Preview, AutomaticCameraFitsTheWholeContainerForAnyShapeAndAspect)
{
    for (const Vec3d size : {Vec3d(2, 1, 0.75), Vec3d(1, 1, 4), Vec3d(4, 0.5, 0.5), Vec3d(0.5, 3, 1)})
        for (const auto& [w, h] : {std::pair{640, 360}, std::pair{200, 300}}) {
            const GridSpec g = domain(size, 0.05);
            const io::Camera cam = io::automaticCamera(g, w, h);
            double left = 1e30, right = -1e30, top = 1e30, bottom = -1e30;
            for (int k = 0; k < 8; ++k) {
                const Vec3d lo = g.origin, hi = g.maxCorner();
                const Vec3d corner((k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]);
                const Vec3d p = io::projectToImage(cam, w, h, corner);
                ASSERT_GT(p[2], 0.0);
                left = std::min(left, p[0]);
                right = std::max(right, p[0]);
                top = std::min(top, p[1]);
                bottom = std::max(bottom, p[1]);
            }
            // Inside with the documented 4% margin (1e-6 of a pixel for rounding) ...
            EXPECT_GE(left, 0.04 * w - 1e-6) << size[0] << " x " << size[1] << " x " << size[2] << ", " << w << " x " << h;
            EXPECT_LE(right, 0.96 * w + 1e-6);
            EXPECT_GE(top, 0.04 * h - 1e-6);
            EXPECT_LE(bottom, 0.96 * h + 1e-6);
            // ... and tight: the box reaches the margin on one side at least (the camera sits at the
            // nearest such distance), so the liquid is not drawn small for nothing.
            const double slack = std::min({left - 0.04 * w, 0.96 * w - right, top - 0.04 * h, 0.96 * h - bottom});
            EXPECT_LT(slack, 1e-3) << size[0] << " x " << size[1] << " x " << size[2];
        }
}

TEST(Preview, TallSplashInATallTankIsNotCropped)
{
    // A 1 x 1 x 4 m column: a pool at the bottom and a blob of spray near the lid.
    const GridSpec g = domain({1, 1, 4}, 0.05);
    const ShapePtr liquid = makeUnion({makeBox({0, 0, 0}, {1, 1, 0.4}), makeSphere({0.5, 0.5, 3.65}, 0.3)});
    const int w = 160, h = 90;
    const io::Image with = render(g, liquid.get(), nullptr, w, h), without = render(g, nullptr, nullptr, w, h);
    int topRow = h, bottomRow = -1, count = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (differs(with, without, x, y)) {
                topRow = std::min(topRow, y);
                bottomRow = std::max(bottomRow, y);
                ++count;
            }
    ASSERT_GT(count, 0);
    // The blob's top (z = 3.95 m) and the pool's bottom front corner are inside the frame, off
    // the top and bottom rows.
    EXPECT_GT(topRow, 1);
    EXPECT_LT(bottomRow, h - 2);
    // The splash shows as a blob: pixels of liquid in the upper third of the image.
    const Vec3d blob = io::projectToImage(automatic(g, w, h), w, h, {0.5, 0.5, 3.65});
    EXPECT_LT(blob[1], h / 3.0);
    EXPECT_TRUE(differs(with, without, int(blob[0]), int(blob[1])));
}

TEST(Preview, FabMaterialIsTintedApartFromSimulatedWater)
{
    // Flat water at z = 0.3 over the whole floor; the half x < 0.5 is FAB material (a window).
    const GridSpec g = domain({1, 1, 0.6}, 0.025);
    const ShapePtr water = makeBox({0, 0, 0}, {1, 1, 0.3});
    const ShapePtr fab = makeBox({-1, -1, -1}, {0.5, 2, 0.3});
    io::Camera cam;
    cam.position = {0.5, 0.3, 2.0};
    cam.target = {0.5, 0.5, 0.3};
    cam.automatic = false;
    const int w = 120, h = 120;
    const io::Image img = render(g, water.get(), fab.get(), w, h, cam);
    const io::Image plain = render(g, water.get(), nullptr, w, h, cam);
    // Points of the surface two cells or more from the seam, on either side.
    int fabGreen = 0, fabPixels = 0, simBlue = 0, simPixels = 0, simUnchanged = 0;
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
            const double y = 0.1 + 0.8 * j / 7.0;
            for (const double x : {0.05 + 0.38 * i / 7.0, 0.57 + 0.38 * i / 7.0}) {
                const Vec3d p = io::projectToImage(cam, w, h, {x, y, 0.3});
                const uint8_t* c = pixel(img, int(p[0]), int(p[1]));
                if (x < 0.5) {
                    ++fabPixels;
                    fabGreen += c[1] > c[2] + 20; // green over blue by 20 levels: a visible hue shift
                } else {
                    ++simPixels;
                    simBlue += c[2] > c[1] + 20;
                    simUnchanged += !differs(img, plain, int(p[0]), int(p[1]));
                }
            }
        }
    EXPECT_EQ(fabGreen, fabPixels);
    EXPECT_EQ(simBlue, simPixels);
    EXPECT_EQ(simUnchanged, simPixels); // simulated water looks as it does without FABs
}

TEST(Preview, ContainerWallsAndEdgesShowAgainstTheSky)
{
    const GridSpec g = domain({2, 1, 0.75}, 0.05);
    const int w = 320, h = 180;
    const io::Camera cam = automatic(g, w, h);
    const io::Image img = render(g, nullptr, nullptr, w, h);
    // The far wall y = 1 (the camera is at -y): just below its top edge is the pane, just above
    // it the sky in nearly the same direction.
    const Vec3d top = io::projectToImage(cam, w, h, {1.0, 1.0, 0.75});
    const int x = int(top[0]), y = int(top[1]);
    const int inside = y + 6, outside = y - 6;
    ASSERT_GE(outside, 0);
    double channelDifference = 0;
    for (int c = 0; c < 3; ++c)
        channelDifference = std::max(channelDifference, std::abs(double(pixel(img, x, inside)[c]) - pixel(img, x, outside)[c]));
    // A faint pane: at least 8 levels off the sky in some channel (visible on a monitor), and not
    // more than 60 (it must not hide liquid against it: it is drawn only where there is none).
    EXPECT_GE(channelDifference, 8.0);
    EXPECT_LE(channelDifference, 60.0);
    // The edge itself is a darker line than the pane below and the sky above it (its darkest
    // pixel within one row of the projected edge: the line is about 1.5 pixels wide).
    double line = 255.0;
    for (int r = y - 1; r <= y + 1; ++r) line = std::min(line, luma(img, x, r));
    EXPECT_LT(line, luma(img, x, inside) - 15.0);
    EXPECT_LT(line, luma(img, x, outside) - 15.0);
}

TEST(Preview, FloorDoesNotSpeckle)
{
    // A long, shallow tank seen from the automatic camera: far floor squares are smaller than a
    // pixel, where one sample per pixel turns the checker into noise. (The speckle of earlier
    // previews was worse: the floor test compared the floor's ray distance, computed by a
    // division, with the box exit computed by a multiplication with the reciprocal, so about
    // one floor pixel in eight missed the floor by rounding and showed the sky: 0.0047 of this
    // image's pixels were isolated dots. The floor is now the box face the ray leaves by.)
    const GridSpec g = domain({8, 2, 0.5}, 0.02);
    const ShapePtr water = makeSphere({1.0, 1.0, 0.0}, 0.3);
    const io::Image img = render(g, water.get(), nullptr, 320, 180);
    // Threshold: half the luma contrast between the two checker colours (about 24 levels), so a
    // lone floor square brighter or darker than all its neighbours counts. Bound: 1 pixel in
    // 2000 (the image has 57,000), about what silhouettes of a sphere and box edges give.
    const double speckle = speckleFraction(img, 12.0);
    EXPECT_LT(speckle, 5e-4) << "speckle fraction " << speckle;
}

TEST(Preview, SpeckleMeasureCountsIsolatedDotsNotEdges)
{
    // The measure itself: a half-black, half-white image has none; ten lone dots on grey are ten.
    io::Image img;
    img.width = img.height = 40;
    img.rgb.assign(40 * 40 * 3, 0);
    for (int y = 0; y < 40; ++y)
        for (int x = 20; x < 40; ++x)
            for (int c = 0; c < 3; ++c) img.rgb[(size_t(y) * 40 + x) * 3 + c] = 255;
    EXPECT_EQ(speckleFraction(img, 12.0), 0.0);
    std::fill(img.rgb.begin(), img.rgb.end(), uint8_t(128));
    for (int d = 0; d < 10; ++d)
        for (int c = 0; c < 3; ++c) img.rgb[(size_t(3 + 3 * d) * 40 + 5 + 3 * d) * 3 + c] = d % 2 ? 255 : 0;
    EXPECT_NEAR(speckleFraction(img, 12.0), 10.0 / (38.0 * 38.0), 1e-12);
}
