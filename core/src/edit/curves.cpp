#include "stsculpt/edit/curves.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "stsculpt/error.h"

namespace stsculpt {

namespace {

/// The segment [i, i + 1] holding `time`, and the parameter in it; clamped at the ends.
template <class T>
std::pair<std::size_t, float> locate(const std::vector<Key<T>>& keys, float time)
{
    if (keys.size() == 1 || time <= keys.front().time) return {0, 0.0f};
    if (time >= keys.back().time) return {keys.size() - 2, 1.0f};
    const auto it = std::upper_bound(keys.begin(), keys.end(), time, [](float t, const Key<T>& k) { return t < k.time; });
    const std::size_t i = std::size_t(it - keys.begin()) - 1;
    return {i, (time - keys[i].time) / (keys[i + 1].time - keys[i].time)};
}

/// Catmull-Rom tangent at key i for non-uniform times, one-sided at the ends.
template <class T>
T tangent(const std::vector<Key<T>>& keys, std::size_t i)
{
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = std::min(i + 1, keys.size() - 1);
    return (keys[b].value - keys[a].value) * (1.0f / (keys[b].time - keys[a].time));
}

template <class T>
T evaluate(const std::vector<Key<T>>& keys, Interpolation interpolation, float time)
{
    if (keys.size() == 1) return keys[0].value;
    const auto [i, s] = locate(keys, time);
    const T& p0 = keys[i].value;
    const T& p1 = keys[i + 1].value;
    if (interpolation == Interpolation::linear) return p0 * (1 - s) + p1 * s;
    const float h = keys[i + 1].time - keys[i].time;
    const float s2 = s * s, s3 = s2 * s;
    return p0 * (2 * s3 - 3 * s2 + 1) + tangent(keys, i) * (h * (s3 - 2 * s2 + s)) + p1 * (-2 * s3 + 3 * s2) +
           tangent(keys, i + 1) * (h * (s3 - s2));
}

template <class T, class Finite>
void check(const std::vector<Key<T>>& keys, const char* name, Finite finite)
{
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (!std::isfinite(keys[i].time) || !finite(keys[i].value))
            throw UsageError(std::string(name) + " key " + std::to_string(i) + " is not finite");
        if (i > 0 && !(keys[i].time > keys[i - 1].time))
            throw UsageError(std::string(name) + " keys must have increasing, distinct times");
    }
}

Quat slerp(Quat a, Quat b, float s)
{
    float c = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
    if (c < 0) {  // the shortest arc
        b = {-b.w, -b.x, -b.y, -b.z};
        c = -c;
    }
    float wa = 1 - s, wb = s;
    if (c < 0.9995f) {
        const float angle = std::acos(c), sine = std::sin(angle);
        wa = std::sin((1 - s) * angle) / sine;
        wb = std::sin(s * angle) / sine;
    }
    return normalized(Quat{wa * a.w + wb * b.w, wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z});
}

} // namespace

float FloatCurve::at(float time) const { return evaluate(keys, interpolation, time); }
Vec3f Vec3Curve::at(float time) const { return evaluate(keys, interpolation, time); }

Quat QuatCurve::at(float time) const
{
    if (keys.size() == 1) return normalized(keys[0].value);
    auto [i, s] = locate(keys, time);
    if (interpolation == Interpolation::smooth) s = s * s * (3 - 2 * s);
    return slerp(normalized(keys[i].value), normalized(keys[i + 1].value), s);
}

void validate(const FloatCurve& curve, const char* name)
{
    check(curve.keys, name, [](float v) { return std::isfinite(v); });
}

void validate(const Vec3Curve& curve, const char* name)
{
    check(curve.keys, name, [](const Vec3f& v) { return is_finite(v); });
}

void validate(const QuatCurve& curve, const char* name)
{
    check(curve.keys, name, [](const Quat& q) {
        return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) &&
               q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z > 0;
    });
}

} // namespace stsculpt
