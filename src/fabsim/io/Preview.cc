/// @brief Sphere-traced previews [Hart 1996] with Schlick's Fresnel approximation [Schlick 1994].
#include "fabsim/io/Preview.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace fabsim::io {

namespace {

struct Ray {
    Vec3d origin, direction;
};

/// Outward normal of the face of `box` nearest to p (a point on its surface).
Vec3d boxFaceNormal(const Aabb& box, const Vec3d& p)
{
    int axis = 0;
    double best = 1e300, sign = -1.0;
    for (int a = 0; a < 3; ++a)
        for (int side = 0; side < 2; ++side) {
            const double d = std::abs(p[a] - (side ? box.max[a] : box.min[a]));
            if (d < best) {
                best = d;
                axis = a;
                sign = side ? 1.0 : -1.0;
            }
        }
    Vec3d n(0.0);
    n[axis] = sign;
    return n;
}

bool intersectBox(const Ray& ray, const Aabb& box, double& t0, double& t1)
{
    t0 = 0.0;
    t1 = 1e30;
    for (int a = 0; a < 3; ++a) {
        const double inv = 1.0 / ray.direction[a];
        double ta = (box.min[a] - ray.origin[a]) * inv, tb = (box.max[a] - ray.origin[a]) * inv;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 <= t1;
}

Vec3d sky(const Vec3d& d)
{
    const double s = std::clamp(0.5 + 0.5 * d[2], 0.0, 1.0);
    return Vec3d(0.85, 0.9, 0.95) * (1.0 - s) + Vec3d(0.35, 0.55, 0.85) * s;
}

Vec3d mix(const Vec3d& a, const Vec3d& b, double s) { return a * (1.0 - s) + b * s; }

} // namespace

Camera automaticCamera(const GridSpec& spec)
{
    const Vec3d lo = spec.origin, hi = spec.maxCorner();
    const Vec3d centre = (lo + hi) * 0.5;
    const double size = length(hi - lo);
    Camera c;
    c.target = Vec3d(centre[0], centre[1], lo[2] + 0.25 * (hi[2] - lo[2]));
    c.position = c.target + normalized(Vec3d(0.45, -1.0, 0.55)) * (1.05 * size);
    c.fovDegrees = 40.0;
    c.automatic = false;
    return c;
}

Image renderPreview(const GridSpec& spec, const Array3<double>& liquidPhi, const BoundaryList& solids,
                    const PreviewSettings& settings)
{
    const Camera cam = settings.camera.automatic ? automaticCamera(spec) : settings.camera;
    const Vec3d forward = normalized(cam.target - cam.position);
    Vec3d right = cross(forward, Vec3d(0, 0, 1));
    if (length(right) < 1e-9) right = Vec3d(1, 0, 0);
    right = normalized(right);
    const Vec3d up = cross(right, forward);
    const double tanHalf = std::tan(0.5 * cam.fovDegrees * kPi / 180.0);
    const double aspect = double(settings.width) / settings.height;
    const Aabb domain{spec.origin, spec.maxCorner()};
    const double dx = spec.dx;
    const Vec3d light = normalized(Vec3d(0.4, -0.3, 0.85));

    const auto liquid = [&](const Vec3d& p) { return liquidPhi.sampleLinear(spec.worldToIndex(p) - Vec3d(0.5)); };
    const auto solid = [&](const Vec3d& p) {
        double d = 1e30;
        for (const auto& s : solids) d = std::min(d, s->signedDistance(p));
        return d;
    };
    const auto normalOf = [&](const auto& f, const Vec3d& p) {
        Vec3d g;
        for (int a = 0; a < 3; ++a) {
            Vec3d lo = p, hi = p;
            lo[a] -= 0.5 * dx;
            hi[a] += 0.5 * dx;
            g[a] = f(hi) - f(lo);
        }
        return normalized(g);
    };

    Image image;
    image.width = settings.width;
    image.height = settings.height;
    image.rgb.assign(size_t(image.width) * image.height * 3, 0);
    tbb::parallel_for(0, image.height, [&](int y) {
        for (int x = 0; x < image.width; ++x) {
            const double sx = (2.0 * (x + 0.5) / image.width - 1.0) * tanHalf * aspect;
            const double sy = (1.0 - 2.0 * (y + 0.5) / image.height) * tanHalf;
            const Ray ray{cam.position, normalized(forward + right * sx + up * sy)};
            Vec3d colour = sky(ray.direction);
            double t0, t1;
            if (intersectBox(ray, domain, t0, t1)) {
                // Floor of the domain, checkered every 4 cells.
                const bool floorHit = ray.direction[2] < 0 && std::abs(ray.direction[2]) > 1e-9;
                const double tFloor = floorHit ? (spec.origin[2] - ray.origin[2]) / ray.direction[2] : 1e30;
                double t = t0;
                int material = 0; // 0 none, 1 liquid, 2 solid
                bool atDomainFace = false; // hit where the ray enters the box: the box face is the surface
                for (int step = 0; step < 512 && t < std::min(t1, tFloor); ++step) {
                    const Vec3d p = ray.origin + ray.direction * t;
                    const double dl = liquid(p), ds = solid(p);
                    const double d = std::min(dl, ds);
                    if (d < 0.05 * dx) {
                        material = dl < ds ? 1 : 2;
                        atDomainFace = step == 0 && t0 > 0.0;
                        break;
                    }
                    t += std::max(0.8 * d, 0.05 * dx);
                }
                if (material == 0 && tFloor <= t1) {
                    const Vec3d p = ray.origin + ray.direction * tFloor;
                    const int cx = int(std::floor((p[0] - spec.origin[0]) / (4 * dx)));
                    const int cy = int(std::floor((p[1] - spec.origin[1]) / (4 * dx)));
                    colour = ((cx + cy) & 1) ? Vec3d(0.55, 0.55, 0.52) : Vec3d(0.42, 0.42, 0.40);
                } else if (material != 0) {
                    const Vec3d p = ray.origin + ray.direction * t;
                    Vec3d n = material == 1 ? normalOf(liquid, p) : normalOf(solid, p);
                    if (atDomainFace) n = boxFaceNormal(domain, p);
                    const double lambert = std::max(0.0, dot(n, light));
                    if (material == 1) {
                        const double cosView = std::clamp(-dot(n, ray.direction), 0.0, 1.0);
                        const double fresnel = 0.02 + 0.98 * std::pow(1.0 - cosView, 5.0);
                        const Vec3d reflected = ray.direction - n * (2.0 * dot(n, ray.direction));
                        const Vec3d body = Vec3d(0.08, 0.32, 0.55) * (0.3 + 0.7 * lambert);
                        colour = mix(body, sky(reflected), std::min(1.0, 0.8 * fresnel + 0.05));
                    } else {
                        colour = Vec3d(0.75, 0.55, 0.35) * (0.3 + 0.7 * lambert);
                    }
                }
            }
            uint8_t* px = &image.rgb[(size_t(y) * image.width + x) * 3];
            for (int a = 0; a < 3; ++a) px[a] = uint8_t(std::lround(255.0 * std::sqrt(std::clamp(colour[a], 0.0, 1.0))));
        }
    });
    return image;
}

} // namespace fabsim::io
