/// @brief Small fixed-size vector and matrix types used throughout fabsim.
///
/// World space is right-handed, SI units (metres, seconds), z is up. `Vec3d` holds a point,
/// a displacement or a velocity; `Mat3d` holds the APIC affine matrix C [Jiang et al. 2015]
/// or a rotation. Both are plain aggregates so that particle arrays stay contiguous.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace fabsim {

template <typename T>
struct Vec3 {
    T e[3] = {T(0), T(0), T(0)};

    constexpr Vec3() = default;
    constexpr Vec3(T x, T y, T z) : e{x, y, z} {}
    constexpr explicit Vec3(T s) : e{s, s, s} {}

    constexpr T& operator[](int axis) { return e[axis]; }
    constexpr const T& operator[](int axis) const { return e[axis]; }
    constexpr T x() const { return e[0]; }
    constexpr T y() const { return e[1]; }
    constexpr T z() const { return e[2]; }

    constexpr Vec3& operator+=(const Vec3& o) { for (int a = 0; a < 3; ++a) e[a] += o.e[a]; return *this; }
    constexpr Vec3& operator-=(const Vec3& o) { for (int a = 0; a < 3; ++a) e[a] -= o.e[a]; return *this; }
    constexpr Vec3& operator*=(T s) { for (int a = 0; a < 3; ++a) e[a] *= s; return *this; }
    constexpr Vec3& operator/=(T s) { for (int a = 0; a < 3; ++a) e[a] /= s; return *this; }
    friend constexpr Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
    friend constexpr Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
    friend constexpr Vec3 operator-(const Vec3& a) { return Vec3(-a.e[0], -a.e[1], -a.e[2]); }
    friend constexpr Vec3 operator*(Vec3 a, T s) { return a *= s; }
    friend constexpr Vec3 operator*(T s, Vec3 a) { return a *= s; }
    friend constexpr Vec3 operator/(Vec3 a, T s) { return a /= s; }
    friend constexpr bool operator==(const Vec3& a, const Vec3& b)
    {
        return a.e[0] == b.e[0] && a.e[1] == b.e[1] && a.e[2] == b.e[2];
    }
};

using Vec3d = Vec3<double>;
using Vec3i = Vec3<int>;
using Vec3f = Vec3<float>;

/// Precision casts for particle storage (single precision) read into double arithmetic.
constexpr Vec3d widen(const Vec3f& a) { return {double(a[0]), double(a[1]), double(a[2])}; }
constexpr Vec3f narrow(const Vec3d& a) { return {float(a[0]), float(a[1]), float(a[2])}; }

template <typename T> constexpr T dot(const Vec3<T>& a, const Vec3<T>& b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <typename T> constexpr Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b)
{
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double length(const Vec3d& a) { return std::sqrt(dot(a, a)); }
inline Vec3d normalized(const Vec3d& a)
{
    const double l = length(a);
    return l > 0 ? a / l : Vec3d(0.0);
}
inline Vec3d cwiseMin(const Vec3d& a, const Vec3d& b)
{
    return {std::min(a[0], b[0]), std::min(a[1], b[1]), std::min(a[2], b[2])};
}
inline Vec3d cwiseMax(const Vec3d& a, const Vec3d& b)
{
    return {std::max(a[0], b[0]), std::max(a[1], b[1]), std::max(a[2], b[2])};
}
inline Vec3d cwiseAbs(const Vec3d& a) { return {std::abs(a[0]), std::abs(a[1]), std::abs(a[2])}; }
inline double maxComponent(const Vec3d& a) { return std::max({a[0], a[1], a[2]}); }

/// Row-major 3x3 matrix: m[row][col].
struct Mat3d {
    double m[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};

    static constexpr Mat3d identity()
    {
        Mat3d r;
        r.m[0][0] = r.m[1][1] = r.m[2][2] = 1.0;
        return r;
    }
    constexpr Vec3d row(int r) const { return {m[r][0], m[r][1], m[r][2]}; }
    constexpr void setRow(int r, const Vec3d& v) { m[r][0] = v[0]; m[r][1] = v[1]; m[r][2] = v[2]; }
    constexpr Mat3d transposed() const
    {
        Mat3d t;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) t.m[r][c] = m[c][r];
        return t;
    }
    friend constexpr Vec3d operator*(const Mat3d& a, const Vec3d& v)
    {
        return {dot(a.row(0), v), dot(a.row(1), v), dot(a.row(2), v)};
    }
    friend constexpr Mat3d operator*(const Mat3d& a, const Mat3d& b)
    {
        Mat3d r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                for (int k = 0; k < 3; ++k) r.m[i][j] += a.m[i][k] * b.m[k][j];
        return r;
    }
};

/// Row-major 3x3 single-precision storage (the APIC matrix of a particle); arithmetic widens
/// to Mat3d.
struct Mat3f {
    float m[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
};
constexpr Mat3d widen(const Mat3f& a)
{
    Mat3d r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[i][j];
    return r;
}
constexpr Mat3f narrow(const Mat3d& a)
{
    Mat3f r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r.m[i][j] = float(a.m[i][j]);
    return r;
}

inline double determinant(const Mat3d& a)
{
    return a.m[0][0] * (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) -
           a.m[0][1] * (a.m[1][0] * a.m[2][2] - a.m[1][2] * a.m[2][0]) +
           a.m[0][2] * (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]);
}

/// a^{-1} by cofactors, given det = determinant(a) != 0 (small, well-conditioned matrices).
inline Mat3d inverse(const Mat3d& a, double det)
{
    Mat3d r;
    const auto& m = a.m;
    r.m[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) / det;
    r.m[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
    r.m[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
    r.m[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) / det;
    r.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
    r.m[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
    r.m[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) / det;
    r.m[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
    r.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
    return r;
}

/// x with a x = b by Cramer's rule, given det = determinant(a) != 0 (for small, well-conditioned
/// systems such as the Jacobian of a near-identity map).
inline Vec3d solve(const Mat3d& a, const Vec3d& b, double det)
{
    Vec3d x;
    for (int c = 0; c < 3; ++c) {
        Mat3d ac = a;
        for (int r = 0; r < 3; ++r) ac.m[r][c] = b[r];
        x[c] = determinant(ac) / det;
    }
    return x;
}

/// Skew matrix [w]x such that [w]x v = w x v; the velocity gradient of a rigid rotation.
inline Mat3d crossMatrix(const Vec3d& w)
{
    Mat3d r;
    r.m[0][1] = -w[2]; r.m[0][2] = w[1];
    r.m[1][0] = w[2];  r.m[1][2] = -w[0];
    r.m[2][0] = -w[1]; r.m[2][1] = w[0];
    return r;
}

/// Unit direction of the gradient of a scalar field f, by central differences with step h
/// (zero where the differences cancel): outward normals of signed distances.
template <typename F>
Vec3d centralDifferenceNormal(F&& f, const Vec3d& x, double h)
{
    Vec3d g;
    for (int a = 0; a < 3; ++a) {
        Vec3d lo = x, hi = x;
        lo[a] -= h;
        hi[a] += h;
        g[a] = f(hi) - f(lo);
    }
    return normalized(g);
}

/// Jacobian G_ij = d v_i / d x_j of a vector field v, by central differences with step h.
template <typename F>
Mat3d centralDifferenceJacobian(F&& v, const Vec3d& x, double h)
{
    Mat3d g;
    for (int j = 0; j < 3; ++j) {
        Vec3d lo = x, hi = x;
        lo[j] -= h;
        hi[j] += h;
        const Vec3d d = (v(hi) - v(lo)) / (2.0 * h);
        for (int i = 0; i < 3; ++i) g.m[i][j] = d[i];
    }
    return g;
}

/// Unit quaternion (w, x, y, z) for keyframed rotations.
struct Quat {
    double w = 1, x = 0, y = 0, z = 0;

    static Quat fromAxisAngle(const Vec3d& axis, double radians);
    Quat conjugate() const { return {w, -x, -y, -z}; }
    friend Quat operator*(const Quat& a, const Quat& b)
    {
        return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    }
    Mat3d toMatrix() const;
    /// Rotation vector (axis * angle, radians) of this quaternion, angle in [0, pi].
    Vec3d log() const;
};

/// Spherical linear interpolation along the shorter arc.
Quat slerp(const Quat& a, const Quat& b, double s);

constexpr double kPi = 3.14159265358979323846;

} // namespace fabsim
