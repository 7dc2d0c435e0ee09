#pragma once
// Bounds-checked reading of untrusted binary data (binary PLY and STL, bobj), with the byte offset
// of every problem for error messages.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt::io_detail {

template <class T>
T byteswapped(T value)
{
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&value, b, sizeof(T));
    return value;
}

/// A value of type T stored at `p` in the given byte order.
template <class T>
T load(const std::byte* p, bool big_endian)
{
    T value;
    std::memcpy(&value, p, sizeof(T));
    if (big_endian != (std::endian::native == std::endian::big)) value = byteswapped(value);
    return value;
}

/// Appends `value` in little-endian order (the byte order of every binary format stsculpt writes).
template <class T>
void append_le(std::vector<std::byte>& out, T value)
{
    if constexpr (std::endian::native == std::endian::big) value = byteswapped(value);
    const auto* p = reinterpret_cast<const std::byte*>(&value);
    out.insert(out.end(), p, p + sizeof(T));
}

class ByteReader {
public:
    /// `offset_base` is added to every reported offset (the bytes may start after a text header);
    /// `unit` names what offsets count ("byte" of the file, or of a decompressed stream).
    ByteReader(std::span<const std::byte> bytes, std::string_view source, std::size_t offset_base = 0,
               std::string_view stream_note = {})
        : bytes_(bytes), source_(source), base_(offset_base), note_(stream_note)
    {
    }

    std::size_t offset() const { return pos_; }
    std::size_t remaining() const { return bytes_.size() - pos_; }
    const std::byte* here() const { return bytes_.data() + pos_; }
    void skip(std::size_t n, std::string_view what)
    {
        require(n, what);
        pos_ += n;
    }

    void require(std::size_t n, std::string_view what) const
    {
        if (remaining() < n)
            fail("truncated: " + std::string(what) + " needs " + std::to_string(n) + " bytes, only " +
                 std::to_string(remaining()) + " remain");
    }

    template <class T>
    T read(std::string_view what, bool big_endian = false)
    {
        require(sizeof(T), what);
        const T v = load<T>(here(), big_endian);
        pos_ += sizeof(T);
        return v;
    }

    [[noreturn]] void fail(std::string problem) const { fail_at(pos_, std::move(problem)); }
    [[noreturn]] void fail_at(std::size_t offset, std::string problem) const
    {
        if (!note_.empty()) problem += " (" + std::string(note_) + ")";
        throw InputError(std::string(source_), InputLocation::byte(base_ + offset), std::move(problem));
    }

private:
    std::span<const std::byte> bytes_;
    std::string_view source_;
    std::size_t base_;
    std::string_view note_;
    std::size_t pos_ = 0;
};

} // namespace stsculpt::io_detail
