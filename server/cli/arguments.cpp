#include "cli/arguments.h"

#include <charconv>
#include <cmath>

#include "stsculpt/error.h"

namespace stsculpt::cli {

Arguments Arguments::parse(const std::vector<std::string>& args, const std::set<std::string>& flags,
                           const std::set<std::string>& options)
{
    Arguments result;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a.size() > 2 && a.starts_with("--")) {
            std::string name = a.substr(2), inline_value;
            const bool has_inline = name.find('=') != std::string::npos;
            if (has_inline) {
                inline_value = name.substr(name.find('=') + 1);
                name = name.substr(0, name.find('='));
            }
            if (flags.count(name) && !has_inline) {
                result.flags_.insert(name);
            } else if (options.count(name)) {
                if (has_inline) {
                    result.values_[name] = inline_value;
                } else {
                    if (i + 1 >= args.size()) throw UsageError("option --" + name + " needs a value");
                    result.values_[name] = args[++i];
                }
            } else {
                throw UsageError("unknown option --" + name);
            }
        } else {
            result.positionals_.push_back(a);
        }
    }
    return result;
}

bool Arguments::has(const std::string& name) const { return flags_.count(name) || values_.count(name); }

std::optional<std::string> Arguments::value(const std::string& name) const
{
    auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    return it->second;
}

std::string Arguments::required(const std::string& name) const
{
    auto v = value(name);
    if (!v) throw UsageError("option --" + name + " is required");
    return *v;
}

std::optional<long long> Arguments::integer(const std::string& name, long long min, long long max) const
{
    auto v = value(name);
    if (!v) return std::nullopt;
    long long parsed = 0;
    auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), parsed);
    if (ec != std::errc() || end != v->data() + v->size() || parsed < min || parsed > max)
        throw UsageError("option --" + name + " must be an integer in [" + std::to_string(min) + ", " +
                         std::to_string(max) + "], got '" + *v + "'");
    return parsed;
}

long long Arguments::required_integer(const std::string& name, long long min, long long max) const
{
    required(name);
    return *integer(name, min, max);
}

float parse_float_value(const std::string& option, const std::string& text)
{
    float v = 0;
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+' && begin + 1 != end && begin[1] != '-') ++begin;  // from_chars refuses a leading '+'
    auto [stop, ec] = std::from_chars(begin, end, v);
    if (text.empty() || ec != std::errc() || stop != end || !std::isfinite(v))
        throw UsageError("option --" + option + " must be a finite number, got '" + text + "'");
    return v;
}

namespace {
std::vector<float> parse_floats(const std::string& option, const std::string& text, std::size_t count, const char* shape)
{
    std::vector<float> values;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        try {
            values.push_back(parse_float_value(option, part));
        } catch (const UsageError&) {
            throw UsageError("option --" + option + " must be " + shape + " (finite numbers), got '" + text + "'");
        }
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    if (values.size() != count)
        throw UsageError("option --" + option + " must be " + shape + " (" + std::to_string(count) + " numbers), got '" + text + "'");
    return values;
}
} // namespace

Vec3f parse_vec3_value(const std::string& option, const std::string& text)
{
    const auto v = parse_floats(option, text, 3, "x,y,z");
    return {v[0], v[1], v[2]};
}

Quat parse_quat_value(const std::string& option, const std::string& text)
{
    const auto v = parse_floats(option, text, 4, "w,x,y,z");
    if (v[0] == 0 && v[1] == 0 && v[2] == 0 && v[3] == 0)
        throw UsageError("option --" + option + " must be a non-zero quaternion w,x,y,z, got '" + text + "'");
    return {v[0], v[1], v[2], v[3]};
}

std::pair<std::size_t, std::size_t> parse_range_value(const std::string& option, const std::string& text)
{
    const std::size_t dash = text.find('-');
    unsigned long long a = 0, b = 0;
    bool ok = dash != std::string::npos && dash > 0 && dash + 1 < text.size();
    if (ok) {
        const char* s = text.data();
        auto r1 = std::from_chars(s, s + dash, a);
        auto r2 = std::from_chars(s + dash + 1, s + text.size(), b);
        ok = r1.ec == std::errc() && r1.ptr == s + dash && r2.ec == std::errc() && r2.ptr == s + text.size();
    }
    if (!ok) throw UsageError("option --" + option + " must be a frame range A-B (A <= B), got '" + text + "'");
    if (a > b) throw UsageError("option --" + option + ": range " + text + " ends before it starts");
    return {static_cast<std::size_t>(a), static_cast<std::size_t>(b)};
}

} // namespace stsculpt::cli
