/// @brief Dense 3D array with x-fastest storage, the storage behind `MacGrid` fields.
///
/// Index space only: `(i, j, k)` are integer indices, never world positions. Linear index
/// `i + nx * (j + ny * k)` so that a row of cells along x is a contiguous range, which the
/// tile-coloured particle-to-grid transfer relies on (with particles sorted the same way).
#pragma once

#include "fabsim/core/Math.h"

#include <cstddef>
#include <vector>

namespace fabsim {

/// Reflect an index beyond [0, n) back inside across the array's walls (-1 -> 0, n -> n - 1),
/// repeatedly for offsets beyond n: the mirror image of a cell across a wall.
inline int mirrorIndex(int c, int n)
{
    while (c < 0 || c >= n) c = c < 0 ? -1 - c : 2 * n - 1 - c;
    return c;
}

template <typename T>
class Array3 {
public:
    Array3() = default;
    explicit Array3(const Vec3i& size, T value = T()) { resize(size, value); }

    void resize(const Vec3i& size, T value = T())
    {
        mSize = size;
        mData.assign(size_t(size[0]) * size_t(size[1]) * size_t(size[2]), value);
    }
    void fill(T value) { std::fill(mData.begin(), mData.end(), value); }

    const Vec3i& size() const { return mSize; }
    size_t count() const { return mData.size(); }
    bool inBounds(int i, int j, int k) const
    {
        return i >= 0 && j >= 0 && k >= 0 && i < mSize[0] && j < mSize[1] && k < mSize[2];
    }
    size_t index(int i, int j, int k) const
    {
        return size_t(i) + size_t(mSize[0]) * (size_t(j) + size_t(mSize[1]) * size_t(k));
    }
    /// `index` of (i, j, k) mirrored into the array across its walls (`mirrorIndex`).
    size_t mirroredIndex(int i, int j, int k) const
    {
        return index(mirrorIndex(i, mSize[0]), mirrorIndex(j, mSize[1]), mirrorIndex(k, mSize[2]));
    }
    /// (i, j, k) of a linear index: the inverse of `index`.
    Vec3i coordinates(size_t n) const
    {
        return {int(n % size_t(mSize[0])), int((n / size_t(mSize[0])) % size_t(mSize[1])),
                int(n / (size_t(mSize[0]) * size_t(mSize[1])))};
    }
    /// Strides of the linear index along each axis.
    Vec3<size_t> strides() const { return {1, size_t(mSize[0]), size_t(mSize[0]) * size_t(mSize[1])}; }

    T& operator()(int i, int j, int k) { return mData[index(i, j, k)]; }
    const T& operator()(int i, int j, int k) const { return mData[index(i, j, k)]; }
    T& operator[](size_t n) { return mData[n]; }
    const T& operator[](size_t n) const { return mData[n]; }
    T* data() { return mData.data(); }
    const T* data() const { return mData.data(); }

    /// Trilinear interpolation at fractional index-space coordinates, clamped to the array.
    T sampleLinear(const Vec3d& ijk) const
    {
        int i0[3];
        double f[3];
        for (int a = 0; a < 3; ++a) {
            const double c = std::clamp(ijk[a], 0.0, double(mSize[a] - 1));
            i0[a] = std::min(int(c), std::max(mSize[a] - 2, 0));
            f[a] = c - i0[a];
        }
        const int i1 = std::min(i0[0] + 1, mSize[0] - 1);
        const int j1 = std::min(i0[1] + 1, mSize[1] - 1);
        const int k1 = std::min(i0[2] + 1, mSize[2] - 1);
        const auto lerp = [](T a, T b, double s) { return T(a + (b - a) * s); };
        const T c00 = lerp((*this)(i0[0], i0[1], i0[2]), (*this)(i1, i0[1], i0[2]), f[0]);
        const T c10 = lerp((*this)(i0[0], j1, i0[2]), (*this)(i1, j1, i0[2]), f[0]);
        const T c01 = lerp((*this)(i0[0], i0[1], k1), (*this)(i1, i0[1], k1), f[0]);
        const T c11 = lerp((*this)(i0[0], j1, k1), (*this)(i1, j1, k1), f[0]);
        return lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]);
    }

private:
    Vec3i mSize{0, 0, 0};
    std::vector<T> mData;
};

} // namespace fabsim
