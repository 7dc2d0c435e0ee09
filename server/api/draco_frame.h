#pragma once
/// \file draco_frame.h
/// \brief Frames as Draco meshes for streaming to the browser (spec rest-api.md "Frames"):
///        positions, faces and the requested per-vertex attributes as generic Draco attributes of
///        the same mesh, so they stay aligned through Draco's vertex reordering.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "stsculpt/triangle_mesh.h"

namespace stsculpt::api {

/// A monotone piecewise-linear scale from levels 0 .. 2^bits - 1 to values. An attribute sent on a
/// scale travels as each value's nearest level (values clamped to the scale's ends), an integer
/// that Draco predicts and entropy-codes exactly, and the header carries the knots, so a receiver
/// maps levels back with no other state. A scale puts its levels where they matter: the frame
/// routes space curvature levels evenly in the browser's colour-map unit (curvature_scale.h).
struct LevelScale {
    int bits = 7;               ///< 1-15: levels 0 .. 2^bits - 1, sent as uint8 (bits <= 8) or int16
    std::vector<float> levels;  ///< knot levels: strictly increasing, from 0 to exactly 2^bits - 1
    std::vector<float> values;  ///< knot values, as many: finite, strictly increasing

    int top_level() const { return (1 << bits) - 1; }
    /// The (real-valued) level of `value`, clamped to the ends. \pre valid()
    float level_of(float value) const;
    /// The value of `level` in [0, top_level()], interpolated between the knots. \pre valid()
    float value_of(float level) const;
    /// Whether the knots satisfy the contract above, with 2 to 64 of them.
    bool valid() const;
};

struct DracoOptions {
    int position_bits = 14;  ///< quantisation of positions, 1-30 bits over the largest bounding-box side
    /// Quantisation of generic float attributes, 1-30 bits over each attribute's largest
    /// per-component range (the error is half a step, range / (2 (2^bits - 1))); 0 sends them
    /// unquantised (exact float32). Integer-valued attributes (region, feature indices) are never
    /// quantised: they travel as integers, exactly.
    int attribute_bits = 10;
    int compression_level = 7;  ///< 0-10; Draco's speed = 10 - level (0: sequential, barely compressed)
    /// Attributes (by name, one component) sent as levels of a scale instead of quantised floats.
    std::vector<std::pair<std::string, LevelScale>> scales;
};

struct DracoFrame {
    std::vector<std::byte> bytes;
    /// The `X-Attributes` header: "name:components:encoding" for each attribute in attribute-id
    /// order after the position, comma-separated, e.g. "curvature:1:float32q8,region:1:uint8".
    /// Encoding is "uint8", "int16" or "int32" for an attribute whose values are all integers (sent
    /// exactly, in the narrowest of these that holds them), "levels<bits>/<level>=<value>/..." for
    /// one sent on a LevelScale (its knots, e.g. "levels7/0=-71.1/36=-14.3/81=0/127=71.1"), else
    /// "float32q<bits>" (quantised) or "float32". Entry k is the GENERIC attribute whose Draco unique id is k + 1 (the position has
    /// unique id 0); empty when no attributes are sent.
    std::string attributes_header;
};

/// Encodes mesh positions and triangles plus the given per-vertex attributes, in that order, as
/// one Draco mesh. Each input vertex that a face uses is one Draco point (unused vertices are not
/// sent) and every attribute maps points to values
/// one to one, with no deduplication: Draco reorders the points, and may split non-manifold
/// vertices, but each attribute value travels with its position.
/// \pre every attribute pointer is non-null, its name non-empty printable ASCII without ',' or
///      ':' (it goes into the header), 1-127 components, vertex_count() * components values; every
///      face index < vertex_count(); positions finite; at least one face (Draco 1.5.5 crashes on
///      an empty mesh); attribute values finite when attribute_bits > 0 or the attribute has a
///      scale; a scale is valid() and its attribute has one component.
/// \post decode_draco_frame(bytes, attributes_header) gives the same faces (count preserved) over
///       positions within one quantisation step of the input, each vertex carrying the attribute
///       values of the input vertex it came from (exactly for integer-valued attributes, within
///       half the local step of a scaled attribute's value clamped to the scale, else within one
///       attribute quantisation step).
/// \throw UsageError when a precondition or an option range is violated; Error when Draco fails.
DracoFrame encode_draco_frame(const TriangleMesh& mesh, const std::vector<const VertexAttribute*>& attributes,
                              const DracoOptions& options = {});

/// Decodes a Draco mesh with its generic attributes (names and component counts from the header,
/// each matched to the generic attribute with unique id k + 1). For tests and tools. Vertex i of
/// the result is Draco point i, not input vertex i.
/// \post the result passes validate().
/// \throw InputError (source "X-Attributes") on a malformed header or one that disagrees with the
///        decoded attributes in count or component counts; InputError (source "draco frame") on
///        bytes that do not decode or decode to an invalid mesh. Draco has no checksum: a corrupted
///        payload may also decode to a different valid mesh.
TriangleMesh decode_draco_frame(const std::vector<std::byte>& bytes, const std::string& attributes_header);

} // namespace stsculpt::api
