#pragma once
/// \file error.h
/// \brief The core library's one error model.
///
/// Every function in `core/` reports failure by throwing one of these types; nothing else escapes
/// (standard library exceptions such as std::bad_alloc excepted). The server maps them to HTTP in one
/// place (InputError and UsageError -> 4xx, NotFoundError -> 404, CancelledError -> job state,
/// everything else -> 500); the CLI maps UsageError to exit code 2 and the rest to 1.

#include <cstdint>
#include <stdexcept>
#include <string>

namespace stsculpt {

/// Base of every error thrown by the core library.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// Where in an input a problem was found: a 1-based line for text formats, a byte offset for binary
/// ones, or neither when the problem concerns the whole input.
struct InputLocation {
    enum class Kind { none, line, byte_offset };
    Kind kind = Kind::none;
    std::uint64_t value = 0;

    static InputLocation line(std::uint64_t l) { return {Kind::line, l}; }
    static InputLocation byte(std::uint64_t b) { return {Kind::byte_offset, b}; }
};

/// Malformed or hostile input data: a file that does not parse, counts that disagree with the data,
/// indices out of range, non-finite coordinates, a header that claims more than the file holds.
/// what() reads "SOURCE: line N: PROBLEM" or "SOURCE: byte N: PROBLEM".
class InputError : public Error {
public:
    InputError(std::string source, InputLocation location, std::string problem);

    const std::string& source() const noexcept { return source_; }
    const InputLocation& location() const noexcept { return location_; }
    const std::string& problem() const noexcept { return problem_; }

private:
    std::string source_;
    InputLocation location_;
    std::string problem_;
};

/// A file or folder that does not exist or cannot be opened or written.
class IoError : public Error {
public:
    using Error::Error;
};

/// An id, frame index or named item that does not exist.
class NotFoundError : public Error {
public:
    using Error::Error;
};

/// A caller's argument out of its documented range (a negative radius, an unknown option value).
class UsageError : public Error {
public:
    using Error::Error;
};

/// A number as error messages print a value the caller gave: plainly, to 6 significant digits
/// ("0", "2.5", "1e-07", "nan"), where std::to_string would print "0.000000".
std::string format_number(double value);

/// Long work stopped because its caller asked it to.
class CancelledError : public Error {
public:
    CancelledError() : Error("cancelled") {}
};

} // namespace stsculpt
