/// @brief Sphere-traced previews [Hart 1996] with Schlick's Fresnel approximation [Schlick 1994]
/// and a box-filtered checker floor (the checker's integral is a triangle wave, so its average
/// over a pixel's footprint, from ray differentials [Igehy 1999], is exact and cheap).
#include "fabsim/io/Preview.h"

#include <tbb/parallel_for.h>

#include <array>
#include <cmath>

namespace fabsim::io {

namespace {

struct Ray {
    Vec3d origin, direction;
};

/// The camera's orthonormal frame and the image plane at unit distance.
struct CameraFrame {
    Vec3d position, forward, right, up;
    double tanHalf = 0.0, aspect = 1.0;
    int width = 1, height = 1;

    CameraFrame(const Camera& cam, int w, int h) : position(cam.position), width(w), height(h)
    {
        forward = normalized(cam.target - cam.position);
        right = cross(forward, Vec3d(0, 0, 1));
        if (length(right) < 1e-9) right = Vec3d(1, 0, 0); // looking straight up or down
        right = normalized(right);
        up = cross(right, forward);
        tanHalf = std::tan(0.5 * cam.fovDegrees * kPi / 180.0);
        aspect = double(w) / h;
    }
    /// (column, row, depth) of a point (see projectToImage).
    Vec3d toImage(const Vec3d& xyz) const
    {
        const Vec3d v = xyz - position;
        const double depth = dot(v, forward);
        if (depth <= 0.0) return {0.0, 0.0, depth};
        const double sx = dot(v, right) / (depth * tanHalf * aspect), sy = dot(v, up) / (depth * tanHalf);
        return {0.5 * (sx + 1.0) * width, 0.5 * (1.0 - sy) * height, depth};
    }
    /// Direction through the image point (column x, row y) in pixels (pixel centres at + 0.5).
    Vec3d direction(double x, double y) const
    {
        const double sx = (2.0 * x / width - 1.0) * tanHalf * aspect;
        const double sy = (1.0 - 2.0 * y / height) * tanHalf;
        return normalized(forward + right * sx + up * sy);
    }
};

/// Where the ray enters and leaves `box`, and through which faces (axis, side 0: min, 1: max).
struct BoxSpan {
    double t0 = 0.0, t1 = 0.0;
    int entryAxis = -1, entrySide = 0; ///< -1: the ray starts inside
    int exitAxis = 0, exitSide = 0;
};

bool intersectBox(const Ray& ray, const Aabb& box, BoxSpan& span)
{
    span.t0 = 0.0;
    span.t1 = 1e30;
    span.entryAxis = -1;
    for (int a = 0; a < 3; ++a) {
        const double inv = 1.0 / ray.direction[a]; // +-inf for an axis-parallel ray: the slab test still holds
        double ta = (box.min[a] - ray.origin[a]) * inv, tb = (box.max[a] - ray.origin[a]) * inv;
        const bool flipped = ta > tb;
        if (flipped) std::swap(ta, tb);
        if (ta > span.t0) {
            span.t0 = ta;
            span.entryAxis = a;
            span.entrySide = flipped ? 1 : 0;
        }
        if (tb < span.t1) {
            span.t1 = tb;
            span.exitAxis = a;
            span.exitSide = flipped ? 0 : 1;
        }
    }
    return span.t0 <= span.t1;
}

Vec3d sky(const Vec3d& d)
{
    const double s = std::clamp(0.5 + 0.5 * d[2], 0.0, 1.0);
    return Vec3d(0.85, 0.9, 0.95) * (1.0 - s) + Vec3d(0.35, 0.55, 0.85) * s;
}

Vec3d mix(const Vec3d& a, const Vec3d& b, double s) { return a * (1.0 - s) + b * s; }

/// Integral of the square wave that is +1 on [0, 1) and -1 on [1, 2) (period 2): a triangle wave.
double squareWaveIntegral(double x)
{
    const double u = x - 2.0 * std::floor(0.5 * x);
    return 1.0 - std::abs(u - 1.0);
}

/// The square wave averaged over [x - w/2, x + w/2] (w in squares); its plain value for w -> 0.
double filteredSquareWave(double x, double w)
{
    if (w < 1e-6) return (x - 2.0 * std::floor(0.5 * x)) < 1.0 ? 1.0 : -1.0;
    return (squareWaveIntegral(x + 0.5 * w) - squareWaveIntegral(x - 0.5 * w)) / w;
}

/// One of the box's 12 edges in the image: end points (column, row) and which faces it joins.
struct ImageEdge {
    double ax = 0, ay = 0, bx = 0, by = 0;
    bool visible = false; ///< some of it is in front of the camera
    bool front = false;   ///< both its faces face the camera: in front of anything inside the box
    bool back = false;    ///< both faces face away: behind anything inside the box
};

/// Distance (pixels) from (x, y) to the segment of `e`.
double distanceToEdge(const ImageEdge& e, double x, double y)
{
    const double ux = e.bx - e.ax, uy = e.by - e.ay, len2 = ux * ux + uy * uy;
    const double s = len2 > 0 ? std::clamp(((x - e.ax) * ux + (y - e.ay) * uy) / len2, 0.0, 1.0) : 0.0;
    return std::hypot(x - e.ax - s * ux, y - e.ay - s * uy);
}

/// The box's edges projected by the camera, clipped to the space in front of it.
std::array<ImageEdge, 12> projectBoxEdges(const Aabb& box, const CameraFrame& frame)
{
    std::array<ImageEdge, 12> edges;
    const double nearDepth = 1e-6 * length(box.max - box.min);
    const auto faces = [&](int axis, int side) { // does the face look at the camera?
        return side ? frame.position[axis] > box.max[axis] : frame.position[axis] < box.min[axis];
    };
    for (int n = 0; n < 12; ++n) {
        const int axis = n / 4, b = (axis + 1) % 3, c = (axis + 2) % 3, sb = n & 1, sc = (n >> 1) & 1;
        Vec3d p, q;
        p[b] = q[b] = sb ? box.max[b] : box.min[b];
        p[c] = q[c] = sc ? box.max[c] : box.min[c];
        p[axis] = box.min[axis];
        q[axis] = box.max[axis];
        // Camera-space depths; keep the part with depth >= nearDepth.
        double dp = dot(p - frame.position, frame.forward), dq = dot(q - frame.position, frame.forward);
        ImageEdge& e = edges[size_t(n)];
        if (dp < nearDepth && dq < nearDepth) continue;
        if (dp < nearDepth) p = p + (q - p) * ((nearDepth - dp) / (dq - dp));
        if (dq < nearDepth) q = q + (p - q) * ((nearDepth - dq) / (dp - dq));
        const Vec3d a = frame.toImage(p), z = frame.toImage(q);
        e = {a[0], a[1], z[0], z[1], true, faces(b, sb) && faces(c, sc), !faces(b, sb) && !faces(c, sc)};
    }
    return edges;
}

/// Coverage (0..1) of a line at distance d (pixels) from its centre line: a Gaussian profile
/// (sigma 0.7 pixel, cut at 2), so that a slanted line keeps the same darkness along its length
/// instead of breaking into dots (a box profile's pixels alternate between full and half cover).
double lineCoverage(double d) { return d > 2.0 ? 0.0 : std::exp(-d * d / (2.0 * 0.7 * 0.7)); }

constexpr double kFarEdgeOpacity = 0.6;   ///< box edges behind the liquid's place
constexpr double kNearEdgeOpacity = 0.25; ///< box edges in front: faint, the liquid shows through
constexpr double kWallOpacity = 0.3;      ///< the far walls, a faint pane over the sky
const Vec3d kWallColour(0.42, 0.48, 0.56);
const Vec3d kEdgeColour(0.15, 0.17, 0.20);
const Vec3d kWaterColour(0.08, 0.32, 0.55);
const Vec3d kFabWaterColour(0.14, 0.56, 0.30); ///< green: reads apart from the blue in any light
const Vec3d kSolidColour(0.75, 0.55, 0.35);
const Vec3d kFloorLight(0.55, 0.55, 0.52), kFloorDark(0.42, 0.42, 0.40);
const Vec3d kLight = normalized(Vec3d(0.4, -0.3, 0.85)); ///< towards the sun

class Renderer {
public:
    Renderer(const PreviewContent& content, const CameraFrame& frame)
        : mContent(content), mFrame(frame), mDomain{content.grid.origin, content.grid.maxCorner()}, mDx(content.grid.dx),
          mEdges(projectBoxEdges(mDomain, frame))
    {
    }

    Vec3d shade(double x, double y) const
    {
        const Ray ray{mFrame.position, mFrame.direction(x, y)};
        Vec3d colour = sky(ray.direction);
        BoxSpan span;
        if (!intersectBox(ray, mDomain, span)) return withEdges(colour, x, y, false);
        double t = span.t0;
        int material = 0; // 0 none, 1 liquid, 2 solid
        for (int step = 0; step < 1024 && t < span.t1; ++step) {
            const Vec3d p = ray.origin + ray.direction * t;
            const double dl = liquid(p), ds = solid(p);
            const double d = std::min(dl, ds);
            if (d < 0.05 * mDx) {
                material = dl < ds ? 1 : 2;
                break;
            }
            t += std::max(0.8 * d, 0.05 * mDx);
        }
        if (material == 0) {
            colour = container(ray, span, x, y);
        } else {
            const Vec3d p = ray.origin + ray.direction * t;
            // Hit where the ray enters the box: the liquid (or solid) is cut by the wall there.
            const bool atWall = t == span.t0 && span.entryAxis >= 0;
            Vec3d n(0.0);
            if (atWall) n[span.entryAxis] = span.entrySide ? 1.0 : -1.0;
            else n = material == 1 ? gradient([&](const Vec3d& q) { return liquid(q); }, p)
                                   : gradient([&](const Vec3d& q) { return solid(q); }, p);
            colour = material == 1 ? water(ray, p, n) : kSolidColour * (0.3 + 0.7 * std::max(0.0, dot(n, kLight)));
        }
        return withEdges(colour, x, y, material != 0);
    }

    /// The box's edges drawn over `colour`: the near ones faint (the liquid shows through), the
    /// outline and the far ones darker, the far ones hidden by liquid or solids (`occluded`).
    Vec3d withEdges(Vec3d colour, double x, double y, bool occluded) const
    {
        for (const ImageEdge& e : mEdges) {
            if (!e.visible || (e.back && occluded)) continue;
            const double c = lineCoverage(distanceToEdge(e, x, y));
            if (c > 1e-3) colour = mix(colour, kEdgeColour, (e.front ? kNearEdgeOpacity : kFarEdgeOpacity) * c);
        }
        return colour;
    }

private:
    double liquid(const Vec3d& p) const { return mContent.liquid ? mContent.liquid->signedDistance(p) : 1e30; }
    double solid(const Vec3d& p) const
    {
        double d = 1e30;
        for (const auto& s : mContent.solids) d = std::min(d, s->signedDistance(p));
        return d;
    }
    template <typename F> Vec3d gradient(const F& f, const Vec3d& p) const
    {
        Vec3d g;
        for (int a = 0; a < 3; ++a) {
            Vec3d lo = p, hi = p;
            lo[a] -= 0.5 * mDx;
            hi[a] += 0.5 * mDx;
            g[a] = f(hi) - f(lo);
        }
        return normalized(g);
    }

    /// How much of the FAB material's tint the liquid surface at p takes: all of it where the
    /// surface lies on the FAB material (within 1/4 cell: the liquid's cell-centred phi and the
    /// FAB's own distance differ by interpolation error there), none a cell away from it.
    double fabWeight(const Vec3d& p) const
    {
        if (!mContent.fabMaterial) return 0.0;
        const double f = mContent.fabMaterial->signedDistance(p);
        return std::clamp((1.0 * mDx - f) / (0.75 * mDx), 0.0, 1.0);
    }

    Vec3d water(const Ray& ray, const Vec3d& p, const Vec3d& n) const
    {
        const double lambert = std::max(0.0, dot(n, kLight));
        const double cosView = std::clamp(-dot(n, ray.direction), 0.0, 1.0);
        const double fresnel = 0.02 + 0.98 * std::pow(1.0 - cosView, 5.0);
        const Vec3d reflected = ray.direction - n * (2.0 * dot(n, ray.direction));
        const Vec3d tint = mix(kWaterColour, kFabWaterColour, fabWeight(p));
        const Vec3d body = tint * (0.3 + 0.7 * lambert);
        return mix(body, sky(reflected), std::min(1.0, 0.8 * fresnel + 0.05));
    }

    /// What the ray sees where it leaves the box: the floor, or a far wall as a faint pane.
    Vec3d container(const Ray& ray, const BoxSpan& span, double x, double y) const
    {
        if (span.exitAxis == 2 && span.exitSide == 0) return floor(ray.origin + ray.direction * span.t1, x, y);
        return mix(sky(ray.direction), kWallColour, kWallOpacity);
    }

    /// The checker (squares of 4 cells) averaged over the pixel's footprint on the floor: the
    /// floor points of the rays through the neighbouring pixel corners bound it.
    Vec3d floor(const Vec3d& p, double x, double y) const
    {
        const double square = 4.0 * mDx, z = mDomain.min[2];
        const Vec3d& eye = mFrame.position;
        const auto onFloor = [&](double px, double py, Vec3d& q) {
            const Vec3d d = mFrame.direction(px, py);
            if (d[2] > -1e-9) return false;
            q = eye + d * ((z - eye[2]) / d[2]);
            return true;
        };
        Vec3d qx, qy;
        double w[2] = {1e30, 1e30}; // footprint per axis, in squares
        if (onFloor(x + 0.5, y, qx) && onFloor(x, y + 0.5, qy))
            for (int a = 0; a < 2; ++a) w[a] = 2.0 * std::max(std::abs(qx[a] - p[a]), std::abs(qy[a] - p[a])) / square;
        double v = 1.0; // the checker is the product of a square wave along x and one along y
        for (int a = 0; a < 2; ++a)
            v *= w[a] > 1e6 ? 0.0 : filteredSquareWave((p[a] - mDomain.min[a]) / square, w[a]);
        return mix(kFloorDark, kFloorLight, 0.5 + 0.5 * v);
    }

    const PreviewContent& mContent;
    const CameraFrame& mFrame;
    Aabb mDomain;
    double mDx;
    std::array<ImageEdge, 12> mEdges;
};

} // namespace

Camera automaticCamera(const GridSpec& grid, int width, int height, double fovDegrees)
{
    const Vec3d lo = grid.origin, hi = grid.maxCorner();
    Camera c;
    c.target = (lo + hi) * 0.5;
    c.fovDegrees = fovDegrees;
    c.automatic = false;
    const Vec3d away = normalized(Vec3d(0.45, -1.0, 0.55)); // from the target towards the camera
    c.position = c.target + away;
    const CameraFrame frame(c, width, height);
    // A corner v (from the target) is in view at distance D when |v.right| and |v.up| are within
    // the half extents of the image plane at its depth D + v.forward: solve each for D.
    const double margin = 1.0 - 2.0 * 0.04;
    const double tx = frame.tanHalf * frame.aspect * margin, ty = frame.tanHalf * margin;
    double distance = 0.0;
    for (int k = 0; k < 8; ++k) {
        const Vec3d corner((k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]);
        const Vec3d v = corner - c.target;
        const double depth = dot(v, frame.forward);
        distance = std::max({distance, std::abs(dot(v, frame.right)) / tx - depth, std::abs(dot(v, frame.up)) / ty - depth});
    }
    c.position = c.target + away * distance;
    return c;
}

Vec3d projectToImage(const Camera& camera, int width, int height, const Vec3d& xyz)
{
    return CameraFrame(camera, width, height).toImage(xyz);
}

Image renderPreview(const PreviewContent& content, const PreviewSettings& settings)
{
    const Camera cam = settings.camera.automatic
                           ? automaticCamera(content.grid, settings.width, settings.height, settings.camera.fovDegrees)
                                                 : settings.camera;
    const CameraFrame frame(cam, settings.width, settings.height);
    const Renderer renderer(content, frame);
    Image image;
    image.width = settings.width;
    image.height = settings.height;
    image.rgb.assign(size_t(image.width) * image.height * 3, 0);
    tbb::parallel_for(0, image.height, [&](int y) {
        for (int x = 0; x < image.width; ++x) {
            const Vec3d colour = renderer.shade(x + 0.5, y + 0.5);
            uint8_t* px = &image.rgb[(size_t(y) * image.width + x) * 3];
            for (int a = 0; a < 3; ++a) px[a] = uint8_t(std::lround(255.0 * std::sqrt(std::clamp(colour[a], 0.0, 1.0))));
        }
    });
    return image;
}

} // namespace fabsim::io
