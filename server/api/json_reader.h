#pragma once
/// \file json_reader.h
/// \brief Internal to stsculpt_api: the strict JSON reader of the project file and the paste
///        parameters codec (unknown fields refused, types and finiteness checked).

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "stsculpt/error.h"
#include "stsculpt/vec3.h"

namespace stsculpt::api::detail {

using nlohmann::json;

/// Reads JSON values with every problem reported as an InputError naming the source (a file, a
/// request) and the field path ("edits[2].position[1]").
class Reader {
public:
    explicit Reader(std::string source) : source_(std::move(source)) {}

    [[noreturn]] void fail(const std::string& field, const std::string& problem) const
    {
        throw InputError(source_, {}, "field " + field + ": " + problem);
    }

    // Refuses fields not in `allowed` and requires those in `required`.
    const json& object(const json& j, const std::string& field, std::initializer_list<const char*> allowed,
                       std::initializer_list<const char*> required = {}) const
    {
        if (!j.is_object()) fail(field, "expected an object");
        const std::set<std::string> names(allowed.begin(), allowed.end());
        for (const auto& [k, v] : j.items())
            if (!names.count(k)) fail(join(field, k), "unknown field");
        for (const char* r : required)
            if (!j.contains(r)) fail(join(field, r), "missing");
        return j;
    }

    const json& array(const json& j, const std::string& field, std::optional<std::size_t> size = std::nullopt) const
    {
        if (!j.is_array()) fail(field, size ? "expected an array of " + std::to_string(*size) + " numbers" : "expected an array");
        if (size && j.size() != *size) fail(field, "expected an array of " + std::to_string(*size) + " numbers, got " + std::to_string(j.size()) + " elements");
        return j;
    }

    float real(const json& j, const std::string& field) const
    {
        if (!j.is_number()) fail(field, "expected a number");
        const double d = j.get<double>();
        const float f = static_cast<float>(d);
        if (!std::isfinite(d) || !std::isfinite(f)) fail(field, "not a finite single-precision number");
        return f;
    }

    std::uint64_t unsigned_integer(const json& j, const std::string& field, std::uint64_t max) const
    {
        if (!j.is_number_integer() || (j.is_number_integer() && !j.is_number_unsigned() && j.get<std::int64_t>() < 0))
            fail(field, "expected a non-negative integer");
        const std::uint64_t v = j.get<std::uint64_t>();
        if (v > max) fail(field, "out of range (at most " + std::to_string(max) + ")");
        return v;
    }

    std::string string(const json& j, const std::string& field) const
    {
        if (!j.is_string()) fail(field, "expected a string");
        return j.get<std::string>();
    }

    bool boolean(const json& j, const std::string& field) const
    {
        if (!j.is_boolean()) fail(field, "expected true or false");
        return j.get<bool>();
    }

    Vec3f vec3(const json& j, const std::string& field) const
    {
        array(j, field, 3);
        return {real(j[0], field + "[0]"), real(j[1], field + "[1]"), real(j[2], field + "[2]")};
    }

    Quat quat(const json& j, const std::string& field) const
    {
        array(j, field, 4);
        return {real(j[0], field + "[0]"), real(j[1], field + "[1]"), real(j[2], field + "[2]"), real(j[3], field + "[3]")};
    }

    static std::string join(const std::string& field, const std::string& name)
    {
        return field.empty() ? name : field + "." + name;
    }
    static std::string index(const std::string& field, std::size_t i) { return field + "[" + std::to_string(i) + "]"; }

    const std::string& source() const { return source_; }

private:
    std::string source_;
};

} // namespace stsculpt::api::detail
