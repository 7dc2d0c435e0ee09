#pragma once
/// \file zip_writer.h
/// \brief The zip archive of an export's result: "stored" entries only (PKWARE APPNOTE 6.3.x,
///        method 0), fixed timestamps, so that the same frames always give the same bytes.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace stsculpt::server {

/// A zip of `files` (name, bytes), in that order, uncompressed, names flagged UTF-8.
/// \throw UsageError when the archive would pass the 32-bit format's limits (4 GiB - 1 bytes or
///        65535 entries).
std::vector<std::byte> make_stored_zip(const std::vector<std::pair<std::string, std::vector<std::byte>>>& files);

} // namespace stsculpt::server
