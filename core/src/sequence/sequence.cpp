#include "stsculpt/sequence/sequence.h"

#include <algorithm>
#include <cctype>
#include <limits>
#include <optional>
#include <string_view>
#include <system_error>

#include "stsculpt/error.h"

namespace stsculpt {

namespace {

namespace fs = std::filesystem;

bool is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/// Digits as a non-negative number; nullopt when they do not fit in int64 (no frame numbering needs
/// that many digits, and wrapping would merge distinct files).
std::optional<std::int64_t> parse_digits(std::string_view digits)
{
    std::int64_t value = 0;
    constexpr std::int64_t max = std::numeric_limits<std::int64_t>::max();
    for (char c : digits) {
        const int d = c - '0';
        if (value > (max - d) / 10) return std::nullopt;
        value = value * 10 + d;
    }
    return value;
}

/// A file-name pattern with exactly one printf integer conversion: prefix, `%[0][N]d`, suffix.
struct FramePattern {
    std::string prefix;
    std::string suffix;
    bool zero_pad = false;
    std::size_t width = 0;

    /// The text printf would produce for `number` with this conversion.
    std::string format_number(std::int64_t number) const
    {
        // Magnitude in unsigned arithmetic so that INT64_MIN does not overflow.
        const std::uint64_t magnitude = number < 0 ? std::uint64_t(-(number + 1)) + 1 : std::uint64_t(number);
        const std::string digits = std::to_string(magnitude);
        const std::string sign = number < 0 ? "-" : "";
        const std::size_t length = sign.size() + digits.size();
        if (length >= width) return sign + digits;
        if (zero_pad) return sign + std::string(width - length, '0') + digits;
        return std::string(width - length, ' ') + sign + digits;
    }

    /// The frame number when `file_name` is exactly what the pattern produces for some number.
    std::optional<std::int64_t> match(std::string_view file_name) const
    {
        if (file_name.size() <= prefix.size() + suffix.size()) return std::nullopt;
        if (!file_name.starts_with(prefix) || !file_name.ends_with(suffix)) return std::nullopt;
        std::string_view field = file_name.substr(prefix.size(), file_name.size() - prefix.size() - suffix.size());
        std::string_view body = field;
        while (!body.empty() && body.front() == ' ') body.remove_prefix(1);
        const bool negative = !body.empty() && body.front() == '-';
        if (negative) body.remove_prefix(1);
        if (body.empty() || !std::all_of(body.begin(), body.end(), is_digit)) return std::nullopt;
        std::optional<std::int64_t> magnitude = parse_digits(body);
        if (!magnitude) return std::nullopt;
        const std::int64_t number = negative ? -*magnitude : *magnitude;
        // Re-formatting and comparing gives printf's exact semantics (padding, width overflow,
        // no spurious leading zeros) without a hand-written rule per flag.
        if (format_number(number) != field) return std::nullopt;
        return number;
    }
};

/// The conversion in a pattern's file-name part, or nullopt when it has no `%` conversion at all.
/// \throw UsageError for a conversion other than `%d`, `%Nd`, `%0Nd`, or more than one.
std::optional<FramePattern> parse_pattern(const std::string& file_name, const std::string& source)
{
    FramePattern pattern;
    bool seen = false;
    std::string* out = &pattern.prefix;
    for (std::size_t i = 0; i < file_name.size(); ++i) {
        const char c = file_name[i];
        if (c != '%') {
            *out += c;
            continue;
        }
        if (i + 1 < file_name.size() && file_name[i + 1] == '%') {
            *out += '%';
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        bool zero = false;
        if (j < file_name.size() && file_name[j] == '0') {
            zero = true;
            ++j;
        }
        const std::size_t width_start = j;
        while (j < file_name.size() && is_digit(file_name[j])) ++j;
        if (j >= file_name.size() || file_name[j] != 'd' || (zero && j == width_start))
            throw UsageError("frame pattern '" + source + "': only %d, %Nd and %0Nd conversions are supported");
        if (seen) throw UsageError("frame pattern '" + source + "' has more than one conversion");
        seen = true;
        const std::string width_text = file_name.substr(width_start, j - width_start);
        if (width_text.size() > 3)
            throw UsageError("frame pattern '" + source + "': field width " + width_text + " is too large");
        pattern.zero_pad = zero;
        pattern.width = width_text.empty() ? 0 : std::stoul(width_text);
        out = &pattern.suffix;
        i = j;
    }
    if (!seen) return std::nullopt;
    return pattern;
}

/// A folder's display name, also for "run/", "." and similar spellings.
std::string folder_name(const fs::path& folder)
{
    std::error_code ec;
    fs::path normal = fs::absolute(folder, ec);
    if (ec) normal = folder;
    normal = normal.lexically_normal();
    if (normal.filename().empty()) normal = normal.parent_path();
    std::string name = normal.filename().string();
    return name.empty() ? normal.string() : name;
}

struct Candidate {
    SequenceFrameFile file;
    MeshFormat format;
};

void require_folder(const fs::path& folder, const std::string& source)
{
    std::error_code ec;
    const fs::file_status status = fs::status(folder, ec);
    if (!fs::exists(status)) throw IoError(source + ": no such folder");
    if (!fs::is_directory(status)) throw IoError(source + ": not a folder (and not a frame pattern with %d)");
}

/// Every regular, non-hidden file of the folder with its frame number, per `number_of`.
template <class NumberOf>
std::vector<Candidate> scan_folder(const fs::path& folder, const std::string& source, NumberOf number_of,
                                   const SequenceLimits& limits, std::string& ignored_example)
{
    std::vector<Candidate> found;
    std::uintmax_t total_bytes = 0;
    std::error_code ec;
    fs::directory_iterator it(folder, ec);
    if (ec) throw IoError(source + ": cannot list the folder: " + ec.message());
    for (const fs::directory_entry& entry : it) {
        const std::string file_name = entry.path().filename().string();
        if (file_name.empty() || file_name.front() == '.') continue;
        std::error_code type_ec;
        if (!entry.is_regular_file(type_ec)) continue;
        const std::optional<MeshFormat> format = format_from_path(entry.path());
        if (!format) continue;
        const std::optional<std::int64_t> number = number_of(file_name);
        if (!number) {
            if (ignored_example.empty()) ignored_example = file_name;
            continue;
        }
        std::error_code size_ec;
        const std::uintmax_t size = entry.file_size(size_ec);
        found.push_back({{*number, entry.path(), size_ec ? 0 : size}, *format});
        // Checked as the files come, so a huge folder is refused without listing all of it.
        if (found.size() > limits.max_frames)
            throw SequenceLimitError(source, SequenceLimitError::Limit::frames, limits.max_frames,
                                     "more than " + std::to_string(limits.max_frames) + " frame files");
        total_bytes += found.back().file.file_size;
        if (total_bytes > limits.max_total_bytes || total_bytes < found.back().file.file_size)
            throw SequenceLimitError(source, SequenceLimitError::Limit::total_bytes, limits.max_total_bytes,
                                     "more than " + std::to_string(limits.max_total_bytes) +
                                         " bytes of frame files");
    }
    return found;
}

} // namespace

std::optional<std::int64_t> frame_number_of(const std::string& file_name)
{
    // Mesh extensions (.obj, .ply, .off, .stl, .bobj.gz) carry no digits, so the last run of digits
    // in the whole name is the one before the extension.
    std::size_t end = file_name.size();
    while (end > 0 && !is_digit(file_name[end - 1])) --end;
    if (end == 0) return std::nullopt;
    std::size_t begin = end;
    while (begin > 0 && is_digit(file_name[begin - 1])) --begin;
    return parse_digits(std::string_view(file_name).substr(begin, end - begin));
}

SequenceListing list_sequence(const std::string& folder_or_pattern, const SequenceLimits& limits)
{
    SequenceListing listing;
    listing.source = folder_or_pattern;
    const fs::path given(folder_or_pattern);

    std::error_code ec;
    const bool is_folder = fs::is_directory(given, ec);
    std::optional<FramePattern> pattern;
    fs::path folder = given;
    if (!is_folder) {
        pattern = parse_pattern(given.filename().string(), folder_or_pattern);
        if (pattern) {
            folder = given.parent_path();
            if (folder.empty()) folder = ".";
            if (!format_from_path(fs::path("x" + pattern->suffix)))
                throw UsageError("frame pattern '" + folder_or_pattern + "' does not end in a mesh extension");
        }
    }
    require_folder(folder, folder_or_pattern);
    listing.name = folder_name(folder);

    std::string ignored_example;
    std::vector<Candidate> found =
        pattern ? scan_folder(folder, folder_or_pattern, [&](const std::string& n) { return pattern->match(n); },
                              limits, ignored_example)
                : scan_folder(folder, folder_or_pattern, frame_number_of, limits, ignored_example);
    if (found.empty()) {
        std::string problem = pattern ? "no file matches the pattern" : "the folder holds no numbered mesh frames";
        if (!ignored_example.empty()) problem += " (" + ignored_example + " has no frame number)";
        throw InputError(folder_or_pattern, {}, problem);
    }

    // Sorting by (number, name) makes the error messages below name the same files on every run,
    // whatever order the file system lists them in.
    std::sort(found.begin(), found.end(), [](const Candidate& a, const Candidate& b) {
        if (a.file.number != b.file.number) return a.file.number < b.file.number;
        return a.file.path.filename() < b.file.path.filename();
    });

    for (const Candidate& c : found)
        if (c.format != found.front().format)
            throw InputError(folder_or_pattern, {},
                             "mixed formats: " + found.front().file.path.filename().string() + " is " +
                                 std::string(format_name(found.front().format)) + ", " +
                                 c.file.path.filename().string() + " is " + std::string(format_name(c.format)));

    for (std::size_t i = 1; i < found.size(); ++i)
        if (found[i].file.number == found[i - 1].file.number)
            throw InputError(folder_or_pattern, {},
                             found[i - 1].file.path.filename().string() + " and " +
                                 found[i].file.path.filename().string() + " have the same frame number " +
                                 std::to_string(found[i].file.number));

    listing.format = found.front().format;
    listing.frames.reserve(found.size());
    for (std::size_t i = 0; i < found.size(); ++i) {
        if (i > 0 && found[i].file.number > found[i - 1].file.number + 1)
            listing.gaps.push_back({found[i - 1].file.number + 1, found[i].file.number - 1});
        listing.frames.push_back(std::move(found[i].file));
    }
    return listing;
}

} // namespace stsculpt
