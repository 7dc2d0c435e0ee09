#pragma once
// Line-oriented scanning of untrusted text (OBJ, OFF, ascii STL, ascii PLY) shared by the readers.
// Numbers go through std::from_chars: locale-free and several times faster than streams.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "stsculpt/error.h"

namespace stsculpt::io_detail {

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// `text` in single quotes for an error message, at most `max_chars` of it (then "..."), every byte
/// outside printable ASCII replaced by '?': a message quoting a binary file stays readable and
/// valid UTF-8, so it survives JSON and terminals. Every reader quotes file text through this.
inline std::string printable_quote(std::string_view text, std::size_t max_chars = 32)
{
    std::string s = "'";
    for (std::size_t i = 0; i < text.size() && i < max_chars; ++i) {
        const auto c = static_cast<unsigned char>(text[i]);
        s += c >= 32 && c < 127 ? static_cast<char>(c) : '?';
    }
    if (text.size() > max_chars) s += "...";
    return s + "'";
}

/// Walks a text buffer one line at a time, tracking the 1-based line number for error messages.
class TextScanner {
public:
    TextScanner(std::span<const std::byte> bytes, std::string_view source)
        : next_(reinterpret_cast<const char*>(bytes.data())), end_(next_ + bytes.size()), source_(source)
    {
    }

    /// Moves to the next line (without its "\n"); false at the end of the input.
    bool next_line()
    {
        if (next_ >= end_) return false;
        ++line_;
        cur_ = next_;
        const void* nl = std::memchr(next_, '\n', static_cast<std::size_t>(end_ - next_));
        eol_ = nl ? static_cast<const char*>(nl) : end_;
        next_ = nl ? eol_ + 1 : end_;
        return true;
    }

    std::uint64_t line() const { return line_; }
    /// False when the input ends inside the current line (no "\n" after it).
    bool line_is_complete() const { return eol_ < end_; }
    std::string_view source() const { return source_; }
    /// Bytes not yet consumed after the current line: where a binary body starts.
    std::size_t bytes_after_line() const { return static_cast<std::size_t>(end_ - next_); }
    /// Bytes from the cursor to the end of the input: bounds counts claimed by a header.
    std::size_t bytes_left() const { return static_cast<std::size_t>(end_ - cur_); }

    void skip_blanks()
    {
        while (cur_ < eol_ && is_blank(*cur_)) ++cur_;
    }
    /// True when only blanks (or a `comment_char` comment) remain on the line.
    bool at_line_end(char comment_char = '#')
    {
        skip_blanks();
        return cur_ == eol_ || *cur_ == comment_char;
    }
    char peek() const { return cur_ < eol_ ? *cur_ : '\n'; }
    void advance() { ++cur_; }

    /// The next run of non-blank characters (empty at the line end).
    std::string_view word()
    {
        skip_blanks();
        const char* b = cur_;
        while (cur_ < eol_ && !is_blank(*cur_)) ++cur_;
        return {b, static_cast<std::size_t>(cur_ - b)};
    }

    /// A finite float; values below float's range round to zero or a subnormal as they would in
    /// any parser, values above it are an error.
    float expect_float(std::string_view what)
    {
        skip_blanks();
        float value = 0;
        const char* first = cur_;
        if (first < eol_ && *first == '+') ++first;  // from_chars refuses a leading '+'
        auto [ptr, ec] = std::from_chars(first, eol_, value);
        if (ec == std::errc::result_out_of_range) {
            double wide = 0;
            auto [wptr, wec] = std::from_chars(first, eol_, wide);
            if (wec != std::errc{} || std::fabs(wide) >= 1.0) fail(std::string(what) + " is out of float range");
            value = static_cast<float>(wide);
            ptr = wptr;
        } else if (ec != std::errc{}) {
            fail("expected " + std::string(what) + ", found " + describe_here());
        }
        if (!std::isfinite(value)) fail(std::string(what) + " is not finite");
        if (ptr < eol_ && !is_blank(*ptr) && *ptr != '#')
            fail("malformed " + std::string(what) + " " + describe_here());
        cur_ = ptr;
        return value;
    }

    /// A decimal integer (optionally signed) that fits in int64.
    std::int64_t expect_integer(std::string_view what)
    {
        skip_blanks();
        const char* first = cur_;
        if (first < eol_ && *first == '+') ++first;
        std::int64_t value = 0;
        auto [ptr, ec] = std::from_chars(first, eol_, value);
        if (ec == std::errc::result_out_of_range) fail(std::string(what) + " is out of range");
        if (ec != std::errc{}) fail("expected " + std::string(what) + ", found " + describe_here());
        cur_ = ptr;
        return value;
    }

    /// Reads an integer that must be followed by a blank, a comment or the line end.
    std::int64_t expect_whole_integer(std::string_view what)
    {
        const std::int64_t v = expect_integer(what);
        if (cur_ < eol_ && !is_blank(*cur_) && *cur_ != '#') fail("malformed " + std::string(what) + " " + describe_here());
        return v;
    }

    /// A short quote of the text at the cursor, for messages.
    std::string describe_here()
    {
        if (cur_ >= eol_) return "the end of the line";
        const char* p = cur_;
        while (p < eol_ && !is_blank(*p)) ++p;
        return printable_quote({cur_, static_cast<std::size_t>(p - cur_)}, 24);
    }

    [[noreturn]] void fail(std::string problem) const
    {
        throw InputError(std::string(source_), InputLocation::line(line_), std::move(problem));
    }

private:
    const char* next_;  // start of the line after the current one
    const char* end_;
    const char* cur_ = nullptr;  // cursor within the current line
    const char* eol_ = nullptr;
    std::uint64_t line_ = 0;
    std::string_view source_;
};

} // namespace stsculpt::io_detail
