#pragma once
/// \file curves.h
/// \brief Keyframed parameters (the paper's future work: "let any edited parameter be
///        key-framed"): keys over clip time, linear or smooth, held constant before the first
///        and after the last key.

#include <vector>

#include "stsculpt/vec3.h"

namespace stsculpt {

enum class Interpolation : unsigned char {
    linear,
    /// Cubic Hermite with Catmull-Rom tangents (one-sided at the ends); for rotations, slerp
    /// with its parameter eased by a smoothstep. Between keys i and i + 1, with h = t[i+1] - t[i]
    /// and s = (time - t[i]) / h:
    ///   p = (2s^3 - 3s^2 + 1) p[i] + (s^3 - 2s^2 + s) h m[i] + (-2s^3 + 3s^2) p[i+1] + (s^3 - s^2) h m[i+1],
    /// m[i] = (p[i+1] - p[i-1]) / (t[i+1] - t[i-1]); at the first and last key the neighbour that
    /// does not exist is the key itself: m[0] = (p[1] - p[0]) / (t[1] - t[0]).
    smooth,
};

template <class T>
struct Key {
    float time = 0;
    T value{};
    friend bool operator==(const Key&, const Key&) = default;
};

struct FloatCurve {
    std::vector<Key<float>> keys;  ///< sorted by time, distinct times
    Interpolation interpolation = Interpolation::linear;
    bool empty() const { return keys.empty(); }
    /// \pre !empty()
    float at(float time) const;
    friend bool operator==(const FloatCurve&, const FloatCurve&) = default;
};

struct Vec3Curve {
    std::vector<Key<Vec3f>> keys;
    Interpolation interpolation = Interpolation::linear;
    bool empty() const { return keys.empty(); }
    Vec3f at(float time) const;
    friend bool operator==(const Vec3Curve&, const Vec3Curve&) = default;
};

struct QuatCurve {
    std::vector<Key<Quat>> keys;
    Interpolation interpolation = Interpolation::linear;
    bool empty() const { return keys.empty(); }
    /// Spherical linear interpolation between neighbouring keys (shortest arc); smooth eases the
    /// parameter with a smoothstep.
    Quat at(float time) const;
    friend bool operator==(const QuatCurve&, const QuatCurve&) = default;
};

/// \throw UsageError when keys are unsorted, share a time, or hold non-finite values.
void validate(const FloatCurve& curve, const char* name);
void validate(const Vec3Curve& curve, const char* name);
void validate(const QuatCurve& curve, const char* name);

} // namespace stsculpt
