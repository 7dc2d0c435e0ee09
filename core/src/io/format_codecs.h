#pragma once
// The per-format readers and encoders behind read_mesh() and encode_mesh().

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "stsculpt/io/mesh_io.h"

namespace stsculpt::io_detail {

using Bytes = std::span<const std::byte>;

TriangleMesh read_obj(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report);
TriangleMesh read_ply(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report);
TriangleMesh read_off(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report);
TriangleMesh read_stl(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report);
TriangleMesh read_bobj(Bytes bytes, std::string_view source, const ReadOptions& options, ReadReport* report);

std::vector<std::byte> encode_obj(const TriangleMesh& mesh);
std::vector<std::byte> encode_ply(const TriangleMesh& mesh);
std::vector<std::byte> encode_bobj(const TriangleMesh& mesh);

} // namespace stsculpt::io_detail
