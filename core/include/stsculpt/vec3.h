#pragma once
/// \file vec3.h
/// \brief The small fixed-size vector used for positions, normals and displacements.

#include <cmath>

namespace stsculpt {

/// Three floats, laid out contiguously so that a std::vector<Vec3f> is a float32 xyz array.
struct Vec3f {
    float x = 0, y = 0, z = 0;

    constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }

    constexpr Vec3f& operator+=(const Vec3f& o) { x += o.x; y += o.y; z += o.z; return *this; }
    constexpr Vec3f& operator-=(const Vec3f& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
    constexpr Vec3f& operator*=(float s) { x *= s; y *= s; z *= s; return *this; }
    friend constexpr Vec3f operator+(Vec3f a, const Vec3f& b) { return a += b; }
    friend constexpr Vec3f operator-(Vec3f a, const Vec3f& b) { return a -= b; }
    friend constexpr Vec3f operator-(const Vec3f& a) { return {-a.x, -a.y, -a.z}; }
    friend constexpr Vec3f operator*(Vec3f a, float s) { return a *= s; }
    friend constexpr Vec3f operator*(float s, Vec3f a) { return a *= s; }
    friend constexpr Vec3f operator/(Vec3f a, float s) { return a *= (1.0f / s); }
    friend constexpr bool operator==(const Vec3f&, const Vec3f&) = default;
};

constexpr float dot(const Vec3f& a, const Vec3f& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3f cross(const Vec3f& a, const Vec3f& b)
{
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float norm(const Vec3f& a) { return std::sqrt(dot(a, a)); }
constexpr float sqrnorm(const Vec3f& a) { return dot(a, a); }
inline float distance(const Vec3f& a, const Vec3f& b) { return norm(a - b); }
/// a / |a|, or the zero vector when |a| is zero.
inline Vec3f normalized(const Vec3f& a)
{
    const float n = norm(a);
    return n > 0 ? a / n : Vec3f{};
}
inline bool is_finite(const Vec3f& a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

/// A rotation as a unit quaternion (w, x, y, z); the default is the identity.
struct Quat {
    float w = 1, x = 0, y = 0, z = 0;

    /// Rotates v (assumes |q| = 1).
    Vec3f rotate(const Vec3f& v) const
    {
        const Vec3f u{x, y, z};
        const Vec3f t = cross(u, v) * 2.0f;
        return v + t * w + cross(u, t);
    }
    friend constexpr bool operator==(const Quat&, const Quat&) = default;
};

/// q / |q|; the identity for a zero quaternion.
inline Quat normalized(const Quat& q)
{
    const float n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    return n > 0 ? Quat{q.w / n, q.x / n, q.y / n, q.z / n} : Quat{};
}

/// The smallest rotation taking unit vector a onto unit vector b (a half-turn about an axis
/// orthogonal to a when they are opposite).
inline Quat rotation_between(const Vec3f& a, const Vec3f& b)
{
    const float c = dot(a, b);
    if (c < -0.999999f) {
        Vec3f axis = cross(Vec3f{1, 0, 0}, a);
        if (sqrnorm(axis) < 1e-6f) axis = cross(Vec3f{0, 1, 0}, a);
        axis = normalized(axis);
        return {0, axis.x, axis.y, axis.z};
    }
    const Vec3f v = cross(a, b);
    return normalized(Quat{1 + c, v.x, v.y, v.z});
}

/// Axis-aligned box; empty() until a point is added.
struct BoundingBox {
    Vec3f min{INFINITY, INFINITY, INFINITY};
    Vec3f max{-INFINITY, -INFINITY, -INFINITY};

    bool empty() const { return min.x > max.x; }
    /// A NaN coordinate is ignored (as std::fmin/fmax would), so min and max never become NaN.
    void add(const Vec3f& p)
    {
        // Comparisons rather than std::fmin/fmax: the same results while min and max are not NaN,
        // and they compile to min/max instructions instead of library calls.
        min = {p.x < min.x ? p.x : min.x, p.y < min.y ? p.y : min.y, p.z < min.z ? p.z : min.z};
        max = {p.x > max.x ? p.x : max.x, p.y > max.y ? p.y : max.y, p.z > max.z ? p.z : max.z};
    }
    void add(const BoundingBox& b)
    {
        if (!b.empty()) { add(b.min); add(b.max); }
    }
    /// The paper's characteristic length L(.): the diagonal of the box (0 when empty).
    float diagonal() const { return empty() ? 0.0f : distance(min, max); }
    Vec3f center() const { return (min + max) * 0.5f; }
};

} // namespace stsculpt
