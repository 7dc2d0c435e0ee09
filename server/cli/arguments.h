#pragma once
/// \file arguments.h
/// \brief Command-line arguments of the batch CLI: positionals, `--flag` and `--option VALUE`.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "stsculpt/vec3.h"

namespace stsculpt::cli {

/// Parsed arguments of one subcommand. Unknown options are usage errors, reported by parse().
class Arguments {
public:
    /// \param flags options that take no value; \param options options that take one value.
    /// \throw UsageError for an unknown option or a missing value.
    static Arguments parse(const std::vector<std::string>& args, const std::set<std::string>& flags,
                           const std::set<std::string>& options);

    const std::vector<std::string>& positionals() const { return positionals_; }
    bool has(const std::string& name) const;
    std::optional<std::string> value(const std::string& name) const;
    /// \throw UsageError when absent.
    std::string required(const std::string& name) const;
    /// \throw UsageError when present but not an integer in [min, max].
    std::optional<long long> integer(const std::string& name, long long min, long long max) const;
    /// integer() that must be present. \throw UsageError.
    long long required_integer(const std::string& name, long long min, long long max) const;

private:
    std::vector<std::string> positionals_;
    std::set<std::string> flags_;
    std::map<std::string, std::string> values_;
};

/// Parsers of option values (for `paste` / `render`); `option` names the option in messages.
/// Each throws UsageError naming the option and quoting the text when it does not parse.
/// A finite float ("0.5", "-2e-3").
float parse_float_value(const std::string& option, const std::string& text);
/// Three finite floats separated by commas: "x,y,z".
Vec3f parse_vec3_value(const std::string& option, const std::string& text);
/// Four finite floats "w,x,y,z", not all zero (returned as given, not normalised).
Quat parse_quat_value(const std::string& option, const std::string& text);
/// An inclusive frame range "A-B" of non-negative integers with A <= B.
std::pair<std::size_t, std::size_t> parse_range_value(const std::string& option, const std::string& text);

} // namespace stsculpt::cli
