#pragma once
/// \file mesh_io.h
/// \brief Readers and writers for the mesh formats liquid caches come in.
///
/// Readers: OBJ, PLY (ascii, binary little and big endian), OFF, STL (ascii and binary), Mantaflow
/// `.bobj.gz`. Writers: OBJ, binary little-endian PLY (per-vertex attributes as float properties),
/// `.bobj.gz`. Polygons are fan-triangulated. All readers are dedicated parsers (see README,
/// "Readers": measured against OpenMesh's).
///
/// Safety contract (every reader): the input is untrusted. No allocation is sized from a count that
/// has not been checked against the bytes actually present; truncation, counts that disagree with
/// the data, indices out of range, NaN/Inf coordinates, an empty mesh and random bytes all throw
/// InputError naming the source, the line (text) or byte offset (binary) and the problem; an empty
/// file is reported as such ("SOURCE: the file is empty"). NaN and infinities are refused in every
/// value a reader keeps (positions, normals, PLY properties). Text quoted from the file in a
/// message has every byte outside printable ASCII replaced by '?'.
/// Tolerated and repaired, since real caches contain them: faces with a repeated vertex index are
/// dropped (counted in ReadReport::degenerate_faces_dropped; in STL, a facet two of whose corners
/// are bitwise-equal positions); zero-area faces with three distinct vertices are kept;
/// non-manifold edges (three or more faces on one edge) and vertices (a bowtie) are kept as they
/// are, neither split nor reported.
///
/// OBJ: a `v` line holds x y z, optionally a weight w (x y z w) or a colour (x y z r g b, as
/// MeshLab and ZBrush write it); the extra numbers are checked and dropped, any other count is
/// refused. Texture coordinates are not kept, but a face corner's `vt` index must name one the
/// file defines, like its `vn` index.
///
/// `.bobj.gz` is inflated as it is read: each count is checked before anything is sized from it
/// (against max_elements, max_decompressed_bytes and the 1032:1 limit of deflate on the compressed
/// size), and the reader stops a 64 KiB look-ahead after the size the counts imply, so a small
/// file that inflates to gigabytes costs no more than the mesh its header describes.
///
/// Attributes the readers keep: OBJ "normal" (3) when every face corner names a `vn` and each
/// vertex is always given the same one (vertices no face uses get the zero vector); PLY every
/// scalar vertex property other than x, y, z: nx, ny, nz as "normal" (3), properties named
/// `<name>_0` .. `<name>_{k-1}` in a row (k >= 2) as one k-component `<name>` (the inverse of the
/// PLY writer), any other as a 1-component attribute named as in the file; NOFF normals; bobj
/// normals (when nN > 0). Binary PLY and bobj refuse bytes after the last element, which means the
/// counts disagree with the data. Error offsets in a `.bobj.gz` count bytes of the decompressed
/// stream, except for gzip errors, which count bytes of the file.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt {

enum class MeshFormat { obj, ply, off, stl, bobj };

/// "obj", "ply", "off", "stl", "bobj".
std::string_view format_name(MeshFormat format);
/// The format of a file name by its extension (case-insensitive; `.bobj.gz` for bobj), or nullopt.
std::optional<MeshFormat> format_from_path(const std::filesystem::path& path);
/// Parses "obj", "ply", "bobj" (also "bobj.gz"), "off", "stl". \throw UsageError otherwise.
MeshFormat parse_format_name(std::string_view name);

struct ReadOptions {
    /// Refuse any element count above this (vertices, faces, polygon corners).
    std::size_t max_elements = std::size_t{1} << 28;
    /// Refuse a decompressed `.bobj.gz` larger than this.
    std::size_t max_decompressed_bytes = std::size_t{4} << 30;
};

/// What a reader repaired or converted.
struct ReadReport {
    std::size_t polygons_triangulated = 0;  ///< input faces with more than 3 corners
    /// Triangles with a repeated vertex index, counted after fan triangulation: a quad with one
    /// doubled corner loses one triangle and keeps the other.
    std::size_t degenerate_faces_dropped = 0;
    std::size_t duplicate_vertices_welded = 0;  ///< STL only: corners merged by exact position
    /// `.bobj.gz` only: bytes inflated from the gzip stream. The reader inflates only what the
    /// header's counts imply (plus at most 64 KiB to notice data beyond them), so after an error
    /// this tells how far a hostile stream got.
    std::size_t decompressed_bytes = 0;
};

/// Reads a mesh from a file, choosing the reader by extension.
/// \throw IoError when the file cannot be opened; InputError when it does not parse or has an
///        unknown extension.
TriangleMesh read_mesh(const std::filesystem::path& path, const ReadOptions& options = {},
                       ReadReport* report = nullptr);

/// Reads a mesh from bytes in memory (for `.bobj.gz`, the gzip stream). `source` names the input in
/// error messages. \throw InputError.
TriangleMesh read_mesh(std::span<const std::byte> bytes, MeshFormat format, std::string_view source,
                       const ReadOptions& options = {}, ReadReport* report = nullptr);

/// Encodes a mesh. OBJ writes `v` and `f` lines (and `vn` when a 3-component "normal" attribute
/// exists); PLY writes binary little endian with every attribute as float properties named
/// `<name>` (1 component) or `<name>_0..<name>_k`; normals as nx, ny, nz; bobj writes positions,
/// normals (computed area-weighted when the mesh has none) and triangles, gzip-compressed.
/// \pre validate(mesh) passes.
std::vector<std::byte> encode_mesh(const TriangleMesh& mesh, MeshFormat format);

/// encode_mesh() written to `path` atomically (temporary file, then rename).
/// \throw IoError when it cannot be written.
void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh, MeshFormat format);

/// Reads a whole file into memory. \throw IoError.
std::vector<std::byte> read_file_bytes(const std::filesystem::path& path);

} // namespace stsculpt
