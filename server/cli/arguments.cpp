#include "cli/arguments.h"

#include <charconv>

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

} // namespace stsculpt::cli
