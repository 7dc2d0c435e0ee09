// Draco frames (server/api/draco_frame.h): attributes stay aligned with their positions through
// Draco's vertex reordering, sizes at the defaults, and the error contract of encode and decode.
//
// Alignment is checked without trusting any vertex order: every attribute is a known function of
// the position it was computed from, so a decoded vertex must sit within one position quantisation
// step of an input vertex whose function values equal its decoded attributes (within one attribute
// quantisation step). An attribute carried by the wrong vertex would be the function of a position
// elsewhere on the surface.
#include <gtest/gtest.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "api/draco_frame.h"
#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "test_meshes.h"

namespace {

using namespace stsculpt;
using api::decode_draco_frame;
using api::DracoOptions;
using api::encode_draco_frame;

// The attribute functions of the original position.
float curvature_of(const Vec3f& p) { return p.x + 2.0f * p.y; }
float feature_of(const Vec3f& p) { return std::floor(10.0f * p.z); }
// Three different components, so a component permutation would show as well.
std::array<float, 3> direction_of(const Vec3f& p) { return {p.y, p.z, p.x}; }

/// The frame with curvature (1), feature (1) and direction (3) computed from its positions.
TriangleMesh with_attributes(TriangleMesh mesh)
{
    mesh.attributes.clear();
    VertexAttribute curvature{"curvature", 1, {}}, feature{"feature", 1, {}}, direction{"direction", 3, {}};
    for (const Vec3f& p : mesh.positions) {
        curvature.values.push_back(curvature_of(p));
        feature.values.push_back(feature_of(p));
        for (float v : direction_of(p)) direction.values.push_back(v);
    }
    mesh.attributes = {curvature, feature, direction};
    return mesh;
}

std::vector<const VertexAttribute*> all_attributes(const TriangleMesh& mesh)
{
    std::vector<const VertexAttribute*> out;
    for (const VertexAttribute& a : mesh.attributes) out.push_back(&a);
    return out;
}

const TriangleMesh& real_frame()
{
    static const TriangleMesh frame =
        with_attributes(read_mesh(test::repo_data("splash-flip-64-excerpt") / "fluid_mesh_0026.bobj.gz"));
    return frame;
}

/// Draco's quantisation step for `bits` over values whose largest per-component range is `range`
/// (AttributeQuantizationTransform: one range for all components, 2^bits - 1 intervals).
double quantisation_step(double range, int bits) { return range / double((1u << bits) - 1); }

/// The largest per-component range of an attribute, as Draco's quantiser computes it.
double attribute_range(const VertexAttribute& a)
{
    double range = 0;
    for (int c = 0; c < a.components; ++c) {
        float lo = a.values[c], hi = a.values[c];
        for (std::size_t i = c; i < a.values.size(); i += a.components) lo = std::min(lo, a.values[i]), hi = std::max(hi, a.values[i]);
        range = std::max(range, double(hi) - double(lo));
    }
    return range;
}

double position_range(const TriangleMesh& mesh)
{
    const BoundingBox box = mesh.bounding_box();
    return std::max({double(box.max.x) - box.min.x, double(box.max.y) - box.min.y, double(box.max.z) - box.min.z});
}

struct PointCloud {
    const std::vector<Vec3f>& points;
    std::size_t kdtree_get_point_count() const { return points.size(); }
    float kdtree_get_pt(std::size_t i, std::size_t dim) const
    {
        return dim == 0 ? points[i].x : dim == 1 ? points[i].y : points[i].z;
    }
    template <class Box>
    bool kdtree_get_bbox(Box&) const
    {
        return false;
    }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointCloud>, PointCloud, 3>;

struct AlignmentReport {
    std::size_t decoded_vertices = 0;
    std::size_t without_near_input = 0;  ///< no input vertex within one position step
    std::size_t misaligned = 0;  ///< near input vertices exist, none with matching attributes
    std::size_t input_not_covered = 0;  ///< input vertices used by a face with no decoded vertex near
    double max_position_error = 0;  ///< to the nearest input vertex, in position steps
};

/// Matches every decoded vertex to the input vertices within `position_tolerance` and counts those
/// whose attributes are not the functions of any of them (within the per-attribute tolerances).
AlignmentReport check_alignment(const TriangleMesh& input, const TriangleMesh& decoded, double position_tolerance,
                                const std::vector<double>& attribute_tolerance)
{
    AlignmentReport r;
    r.decoded_vertices = decoded.vertex_count();
    const PointCloud cloud{input.positions};
    KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    std::vector<std::pair<std::uint32_t, float>> near;
    const float radius_sq = float(position_tolerance * position_tolerance);
    for (std::size_t i = 0; i < decoded.vertex_count(); ++i) {
        const Vec3f q = decoded.positions[i];
        const float query[3] = {q.x, q.y, q.z};
        std::uint32_t nearest = 0;
        float nearest_sq = 0;
        tree.knnSearch(query, 1, &nearest, &nearest_sq);
        r.max_position_error = std::max(r.max_position_error, std::sqrt(double(nearest_sq)) / position_tolerance);
        tree.radiusSearch(query, radius_sq, near, nanoflann::SearchParams());
        if (near.empty()) {
            ++r.without_near_input;
            continue;
        }
        bool matched = false;
        for (const auto& [j, d2] : near) {
            const Vec3f p = input.positions[j];
            const std::array<float, 3> dir = direction_of(p);
            bool ok = true;
            for (const VertexAttribute& a : decoded.attributes) {
                const std::size_t k = &a - decoded.attributes.data();
                if (a.name == "curvature")
                    ok = ok && std::abs(a.values[i] - curvature_of(p)) <= attribute_tolerance[k];
                else if (a.name == "feature")
                    ok = ok && std::abs(a.values[i] - feature_of(p)) <= attribute_tolerance[k];
                else if (a.name == "direction")
                    for (int c = 0; c < 3; ++c) ok = ok && std::abs(a.values[3 * i + c] - dir[c]) <= attribute_tolerance[k];
                else
                    ADD_FAILURE() << "unexpected attribute " << a.name;
            }
            if (ok) {
                matched = true;
                break;
            }
        }
        if (!matched) ++r.misaligned;
    }
    // The other direction: no referenced input vertex was dropped.
    std::vector<bool> used(input.vertex_count(), false);
    for (const Triangle& t : input.triangles)
        for (std::uint32_t v : t) used[v] = true;
    const PointCloud decoded_cloud{decoded.positions};
    KdTree decoded_tree(3, decoded_cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    for (std::size_t j = 0; j < input.vertex_count(); ++j) {
        if (!used[j]) continue;
        const float query[3] = {input.positions[j].x, input.positions[j].y, input.positions[j].z};
        std::uint32_t nearest = 0;
        float nearest_sq = 0;
        decoded_tree.knnSearch(query, 1, &nearest, &nearest_sq);
        if (nearest_sq > radius_sq) ++r.input_not_covered;
    }
    return r;
}

/// Tolerances: one full quantisation step (Draco's rounding error is half a step; the other half
/// absorbs float rounding), or a few ulps for unquantised attributes.
std::vector<double> attribute_tolerances(const TriangleMesh& mesh, int bits)
{
    std::vector<double> out;
    for (const VertexAttribute& a : mesh.attributes) out.push_back(bits > 0 ? quantisation_step(attribute_range(a), bits) : 0.0);
    return out;
}

void expect_aligned(const TriangleMesh& input, const DracoOptions& options)
{
    const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input), options);
    const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
    ASSERT_EQ(decoded.attributes.size(), 3u);
    EXPECT_EQ(decoded.attributes[0].name, "curvature");
    EXPECT_EQ(decoded.attributes[1].name, "feature");
    EXPECT_EQ(decoded.attributes[2].name, "direction");
    EXPECT_EQ(decoded.attributes[2].components, 3);
    EXPECT_EQ(decoded.face_count(), input.face_count());
    const double step = quantisation_step(position_range(input), options.position_bits);
    const AlignmentReport r = check_alignment(input, decoded, step, attribute_tolerances(input, options.attribute_bits));
    EXPECT_GE(r.decoded_vertices, 1u);
    EXPECT_EQ(r.without_near_input, 0u) << "max error " << r.max_position_error << " steps";
    EXPECT_EQ(r.misaligned, 0u) << "of " << r.decoded_vertices;
    EXPECT_EQ(r.input_not_covered, 0u);
    EXPECT_LE(r.max_position_error, 1.0);
}

TEST(DracoFrame, RealFrameAttributesStayAlignedAtDefaults)
{
    const TriangleMesh& input = real_frame();
    ASSERT_GT(input.vertex_count(), 50000u);
    expect_aligned(input, {});
}

TEST(DracoFrame, AlignmentCheckCatchesMisalignedAttributes)
{
    // The checker itself: attributes rotated by one vertex must be reported, else the alignment
    // tests above would pass vacuously.
    const TriangleMesh& input = real_frame();
    const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input));
    TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
    for (VertexAttribute& a : decoded.attributes)
        std::rotate(a.values.begin(), a.values.begin() + a.components, a.values.end());
    const AlignmentReport r = check_alignment(input, decoded, quantisation_step(position_range(input), 14),
                                              attribute_tolerances(input, 10));
    EXPECT_GT(r.misaligned, decoded.vertex_count() / 2);
}

TEST(DracoFrame, RealFrameIsReorderedYetAligned)
{
    // The premise of the alignment test: Draco does reorder, so input order would not do.
    const TriangleMesh& input = real_frame();
    const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input));
    const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
    const double step = quantisation_step(position_range(input), 14);
    std::size_t same_place = 0;
    const std::size_t n = std::min(input.vertex_count(), decoded.vertex_count());
    for (std::size_t i = 0; i < n; ++i) same_place += norm(decoded.positions[i] - input.positions[i]) <= step;
    EXPECT_LT(same_place, n / 10);
}

TEST(DracoFrame, RealFrameAlignedAtEveryLevelAndWithoutAttributeQuantisation)
{
    const TriangleMesh& input = real_frame();
    for (int level : {0, 5, 10}) {
        SCOPED_TRACE("level " + std::to_string(level));
        expect_aligned(input, {.compression_level = level});
    }
    // Unquantised: the values must come back exactly as computed from the original position.
    SCOPED_TRACE("attribute_bits 0");
    expect_aligned(input, {.attribute_bits = 0});
}

TEST(DracoFrame, RealFramePayloadAtMostOneTwentyFifthOfRaw)
{
    const TriangleMesh& input = real_frame();
    const std::size_t floats_per_vertex = 3 + 1 + 1 + 3;
    const std::size_t raw = input.vertex_count() * floats_per_vertex * 4 + input.face_count() * 3 * 4;
    const api::DracoFrame with = encode_draco_frame(input, all_attributes(input));
    EXPECT_LE(with.bytes.size() * 25, raw) << with.bytes.size() << " of " << raw;
    RecordProperty("bytes_with_attributes", int(with.bytes.size()));
    RecordProperty("raw_with_attributes", int(raw));
    const std::size_t raw_geometry = input.vertex_count() * 12 + input.face_count() * 12;
    const api::DracoFrame without = encode_draco_frame(input, {});
    EXPECT_LE(without.bytes.size() * 25, raw_geometry) << without.bytes.size() << " of " << raw_geometry;
    EXPECT_LT(without.bytes.size(), with.bytes.size());
    RecordProperty("bytes_geometry", int(without.bytes.size()));
    RecordProperty("raw_geometry", int(raw_geometry));
    // Draco may split non-manifold vertices; recorded to see whether this frame has any.
    RecordProperty("input_vertices", int(input.vertex_count()));
    RecordProperty("decoded_vertices_with_attributes",
                   int(decode_draco_frame(with.bytes, with.attributes_header).vertex_count()));
    RecordProperty("decoded_vertices_geometry", int(decode_draco_frame(without.bytes, "").vertex_count()));
}

TEST(DracoFrame, HeaderNamesAttributesInOrder)
{
    const TriangleMesh input = with_attributes(test::icosphere(2));
    // feature_of gives integers from -1 up: int16, whatever the float quantisation.
    EXPECT_EQ(encode_draco_frame(input, all_attributes(input)).attributes_header,
              "curvature:1:float32q10,feature:1:int16,direction:3:float32q10");
    EXPECT_EQ(encode_draco_frame(input, {&input.attributes[2], &input.attributes[0]}, {.attribute_bits = 0})
                  .attributes_header,
              "direction:3:float32,curvature:1:float32");
    EXPECT_EQ(encode_draco_frame(input, {&input.attributes[1]}, {.attribute_bits = 12}).attributes_header,
              "feature:1:int16");
}

TEST(DracoFrame, IntegerAttributesTravelExactlyInTheNarrowestType)
{
    // A 0/1 mask, labels from -1 to 30000 and values past 2^24 (a float holds them, a 10-bit
    // quantisation over their range would not): each comes back exactly; one non-integer value
    // makes an attribute float32 again.
    TriangleMesh input = test::icosphere(2);
    input.attributes.clear();
    const std::size_t n = input.vertex_count();
    VertexAttribute mask{"mask", 1, {}}, labels{"labels", 1, {}}, big{"big", 1, {}}, halves{"halves", 1, {}};
    for (std::size_t v = 0; v < n; ++v) {
        mask.values.push_back(input.positions[v].z > 0 ? 1.0f : 0.0f);
        labels.values.push_back(v % 7 == 0 ? -1.0f : float((v * 997) % 30001));
        big.values.push_back(float(16777216 + 2 * (v % 1000)) * (v % 2 ? 1.0f : -1.0f));
        halves.values.push_back(v == 5 ? 0.5f : float(v % 3));
    }
    input.attributes = {mask, labels, big, halves};
    const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input));
    EXPECT_EQ(frame.attributes_header, "mask:1:uint8,labels:1:int16,big:1:int32,halves:1:float32q10");
    const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
    ASSERT_EQ(decoded.vertex_count(), n);  // a closed manifold sphere: no vertex split
    // Points come back reordered: each decoded vertex is matched with the input vertex at its
    // position (the icosphere's vertices are far apart next to the quantisation step).
    std::size_t exact = 0;
    for (std::size_t i = 0; i < n; ++i) {
        std::size_t nearest = 0;
        for (std::size_t j = 1; j < n; ++j)
            if (distance(input.positions[j], decoded.positions[i]) < distance(input.positions[nearest], decoded.positions[i])) nearest = j;
        bool same = true;
        for (int k = 0; k < 3; ++k) same = same && decoded.attributes[std::size_t(k)].values[i] == input.attributes[std::size_t(k)].values[nearest];
        exact += same ? 1 : 0;
    }
    EXPECT_EQ(exact, n);
}

TEST(DracoFrame, SubsetInAnyOrderStaysAligned)
{
    const TriangleMesh input = with_attributes(test::icosphere(3));
    const api::DracoFrame frame = encode_draco_frame(input, {&input.attributes[2], &input.attributes[0]});
    const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
    ASSERT_EQ(decoded.attributes.size(), 2u);
    EXPECT_EQ(decoded.attributes[0].name, "direction");
    EXPECT_EQ(decoded.attributes[1].name, "curvature");
    const AlignmentReport r = check_alignment(input, decoded, quantisation_step(position_range(input), 14),
                                              {quantisation_step(attribute_range(input.attributes[2]), 10),
                                               quantisation_step(attribute_range(input.attributes[0]), 10)});
    EXPECT_EQ(r.without_near_input, 0u);
    EXPECT_EQ(r.misaligned, 0u);
}

TEST(DracoFrame, EmptyAttributeListWorks)
{
    const TriangleMesh input = test::icosphere(3);
    const api::DracoFrame frame = encode_draco_frame(input, {});
    EXPECT_EQ(frame.attributes_header, "");
    const TriangleMesh decoded = decode_draco_frame(frame.bytes, "");
    EXPECT_TRUE(decoded.attributes.empty());
    EXPECT_EQ(decoded.vertex_count(), input.vertex_count());  // closed manifold: no splits
    EXPECT_EQ(decoded.face_count(), input.face_count());
    const AlignmentReport r = check_alignment(input, decoded, quantisation_step(position_range(input), 14), {});
    EXPECT_EQ(r.without_near_input, 0u);
    EXPECT_EQ(r.input_not_covered, 0u);
}

TEST(DracoFrame, UnusedVerticesAreLeftOutAtEveryLevel)
{
    // Draco 1.5.5's level 0 (sequential) writes streams with unused points its decoder rejects.
    TriangleMesh input = with_attributes(test::icosphere(2));
    input.positions.push_back({5, 5, 5});  // used by no face
    input = with_attributes(input);
    for (int level : {0, 7, 10}) {
        SCOPED_TRACE("level " + std::to_string(level));
        const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input), {.compression_level = level});
        const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
        EXPECT_EQ(decoded.vertex_count(), input.vertex_count() - 1);
        EXPECT_EQ(decoded.face_count(), input.face_count());
        const AlignmentReport r = check_alignment(input, decoded, quantisation_step(position_range(input), 14),
                                                  attribute_tolerances(input, 10));
        EXPECT_EQ(r.without_near_input, 0u);
        EXPECT_EQ(r.misaligned, 0u);
        EXPECT_EQ(r.input_not_covered, 0u);
    }
}

TEST(DracoFrame, NonManifoldVertexKeepsItsAttributes)
{
    // Two fans of an icosphere's pole glued at one vertex: Draco may split the shared vertex, and
    // each copy must still carry that vertex's attributes.
    TriangleMesh a = test::icosphere(1), b = test::icosphere(1, 1.0f, {0, 2 * 1.0f, 0});
    TriangleMesh input = a;
    const auto offset = std::uint32_t(a.vertex_count());
    for (Vec3f p : b.positions) input.positions.push_back(p);
    for (Triangle t : b.triangles) input.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    // Weld b's lowest vertex onto a's highest: a vertex shared by two closed surfaces.
    std::uint32_t top = 0, bottom = offset;
    for (std::uint32_t v = 0; v < offset; ++v) top = input.positions[v].y > input.positions[top].y ? v : top;
    for (std::uint32_t v = offset; v < input.vertex_count(); ++v)
        bottom = input.positions[v].y < input.positions[bottom].y ? v : bottom;
    input.positions[bottom] = input.positions[top];
    for (Triangle& t : input.triangles)
        for (std::uint32_t& v : t) v = v == bottom ? top : v;
    input = with_attributes(input);
    for (int level : {0, 7}) {
        SCOPED_TRACE("level " + std::to_string(level));
        const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input), {.compression_level = level});
        const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
        EXPECT_EQ(decoded.face_count(), input.face_count());
        const AlignmentReport r = check_alignment(input, decoded, quantisation_step(position_range(input), 14),
                                                  attribute_tolerances(input, 10));
        EXPECT_EQ(r.without_near_input, 0u);
        EXPECT_EQ(r.misaligned, 0u);
        EXPECT_EQ(r.input_not_covered, 0u);
        RecordProperty("decoded_vertices_level_" + std::to_string(level), int(decoded.vertex_count()));
    }
}

TEST(DracoFrame, EmptyMeshIsUsageError)
{
    EXPECT_THROW(encode_draco_frame(TriangleMesh{}, {}), UsageError);
    TriangleMesh points_only;
    points_only.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    EXPECT_THROW(encode_draco_frame(points_only, {}), UsageError);
}

TEST(DracoFrame, WrongValueCountIsUsageError)
{
    const TriangleMesh input = with_attributes(test::icosphere(1));
    VertexAttribute short_one = input.attributes[0];
    short_one.values.pop_back();
    EXPECT_THROW(encode_draco_frame(input, {&short_one}), UsageError);
    VertexAttribute wrong_components = input.attributes[0];
    wrong_components.components = 2;  // 42 values are not 42 x 2
    EXPECT_THROW(encode_draco_frame(input, {&wrong_components}), UsageError);
}

TEST(DracoFrame, BadArgumentsAreUsageErrors)
{
    const TriangleMesh input = with_attributes(test::icosphere(1));
    EXPECT_THROW(encode_draco_frame(input, {nullptr}), UsageError);
    for (const char* name : {"", "a,b", "a:b", "a b"}) {
        VertexAttribute bad = input.attributes[0];
        bad.name = name;
        EXPECT_THROW(encode_draco_frame(input, {&bad}), UsageError) << "'" << name << "'";
    }
    VertexAttribute zero = input.attributes[0];
    zero.components = 0;
    zero.values.clear();
    EXPECT_THROW(encode_draco_frame(input, {&zero}), UsageError);
    EXPECT_THROW(encode_draco_frame(input, {}, {.position_bits = 0}), UsageError);
    EXPECT_THROW(encode_draco_frame(input, {}, {.position_bits = 31}), UsageError);
    EXPECT_THROW(encode_draco_frame(input, {}, {.attribute_bits = -1}), UsageError);
    EXPECT_THROW(encode_draco_frame(input, {}, {.compression_level = 11}), UsageError);
    EXPECT_THROW(encode_draco_frame(input, {}, {.compression_level = -1}), UsageError);
    TriangleMesh broken = input;
    broken.triangles[0][1] = std::uint32_t(broken.vertex_count());
    EXPECT_THROW(encode_draco_frame(broken, {}), UsageError);
    broken = input;
    broken.positions[3].y = std::nanf("");
    EXPECT_THROW(encode_draco_frame(broken, {}), UsageError);
    VertexAttribute infinite = input.attributes[0];
    infinite.values[5] = INFINITY;
    EXPECT_THROW(encode_draco_frame(input, {&infinite}), UsageError);  // quantised: no range
    EXPECT_NO_THROW(encode_draco_frame(input, {&infinite}, {.attribute_bits = 0}));
}

/// A scale over [low, high] with a knot at `middle`, 1/4 of the levels below it: uneven steps.
api::LevelScale uneven_scale(int bits, float low, float middle, float high)
{
    api::LevelScale scale;
    scale.bits = bits;
    scale.levels = {0, 0.25f * float(scale.top_level()), float(scale.top_level())};
    scale.values = {low, middle, high};
    return scale;
}

TEST(DracoFrame, ScaledAttributesTravelAsTheirNearestLevel)
{
    // Curvature x + 2y on a real frame, on 7- and 12-bit scales (uint8 and int16 levels) that span
    // part of its range: each decoded vertex carries the value of the level nearest its input
    // vertex's curvature clamped to the scale, and of no other level.
    const TriangleMesh& input = real_frame();
    float low = input.attributes[0].values[0], high = low;
    for (const float v : input.attributes[0].values) low = std::min(low, v), high = std::max(high, v);
    for (const int bits : {7, 12}) {
        const api::LevelScale scale = uneven_scale(bits, low + 0.1f * (high - low), low + 0.4f * (high - low), high - 0.1f * (high - low));
        const api::DracoFrame frame =
            encode_draco_frame(input, {&input.attributes[0], &input.attributes[1]}, {.scales = {{"curvature", scale}}});
        EXPECT_EQ(frame.attributes_header.substr(0, frame.attributes_header.find('/')), "curvature:1:levels" + std::to_string(bits));
        const TriangleMesh decoded = decode_draco_frame(frame.bytes, frame.attributes_header);
        ASSERT_EQ(decoded.attributes.size(), 2u);
        const std::vector<float>& sent = decoded.attributes[0].values;
        // The nearest level's value, computed from the knots here.
        auto level_value = [&](double level) {
            const double split = 0.25 * scale.top_level();
            return level <= split ? scale.values[0] + level / split * (scale.values[1] - scale.values[0])
                                  : scale.values[1] + (level - split) / (scale.top_level() - split) * (scale.values[2] - scale.values[1]);
        };
        const double tolerance = 1e-5 * (high - low);
        // Where v lies half-way between two levels (the frame's x + 2y repeats such values),
        // float rounding may pick either.
        auto carries = [&](float sent_value, float v) {
            const double c = std::clamp(double(v), double(scale.values[0]), double(scale.values[2]));
            const double split = 0.25 * scale.top_level();
            const double level = c <= scale.values[1] ? (c - scale.values[0]) / (scale.values[1] - scale.values[0]) * split
                                                      : split + (c - scale.values[1]) / (scale.values[2] - scale.values[1]) * (scale.top_level() - split);
            const bool tie = std::abs(level - std::floor(level) - 0.5) < 1e-3;
            if (tie)
                return std::abs(sent_value - level_value(std::floor(level))) <= tolerance ||
                       std::abs(sent_value - level_value(std::ceil(level))) <= tolerance;
            return std::abs(sent_value - level_value(std::round(level))) <= tolerance;
        };
        std::size_t misaligned = 0, clamped = 0;
        const double step = quantisation_step(position_range(input), DracoOptions{}.position_bits);
        const PointCloud cloud{input.positions};
        KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
        std::vector<std::pair<std::uint32_t, float>> near;
        for (std::size_t i = 0; i < decoded.vertex_count(); ++i) {
            const float query[3] = {decoded.positions[i].x, decoded.positions[i].y, decoded.positions[i].z};
            tree.radiusSearch(query, float(step * step), near, nanoflann::SearchParams());
            const bool any = std::any_of(near.begin(), near.end(), [&](const auto& hit) {
                return carries(sent[i], input.attributes[0].values[hit.first]) &&
                       decoded.attributes[1].values[i] == input.attributes[1].values[hit.first];
            });
            misaligned += any ? 0 : 1;
            clamped += sent[i] == scale.values[0] || sent[i] == scale.values[2] ? 1 : 0;
        }
        EXPECT_EQ(misaligned, 0u) << bits << " bits, of " << decoded.vertex_count();
        EXPECT_GT(clamped, decoded.vertex_count() / 20) << "the ends were not exercised";
    }
}

TEST(DracoFrame, BadScalesAreUsageErrorsAndBadLevelsInputErrors)
{
    const TriangleMesh input = with_attributes(test::icosphere(2));
    const api::LevelScale good = uneven_scale(7, -1, 0, 1);
    EXPECT_EQ(encode_draco_frame(input, {&input.attributes[0]}, {.scales = {{"curvature", uneven_scale(3, -1, 0.5f, 4)}}}).attributes_header,
              "curvature:1:levels3/0=-1/1.75=0.5/7=4");
    std::vector<api::LevelScale> bads(5, good);
    bads[0].levels.back() = 126;  // not the top level
    bads[1].values[1] = -1;       // not increasing
    bads[2].bits = 16;
    bads[3].values.pop_back();
    bads[4].values[2] = std::numeric_limits<float>::infinity();
    EXPECT_TRUE(good.valid());
    for (const api::LevelScale& bad : bads) {
        EXPECT_FALSE(bad.valid());
        EXPECT_THROW(encode_draco_frame(input, {&input.attributes[0]}, {.scales = {{"curvature", bad}}}), UsageError);
    }
    EXPECT_THROW(encode_draco_frame(input, {&input.attributes[2]}, {.scales = {{"direction", good}}}), UsageError)
        << "three components";
    TriangleMesh with_nan = input;
    with_nan.attributes[0].values[3] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(encode_draco_frame(with_nan, {&with_nan.attributes[0]}, {.attribute_bits = 0, .scales = {{"curvature", good}}}), UsageError);

    // Decoding: the knots are checked like the rest of the header, and the stream's levels
    // against the scale's top.
    const api::DracoFrame frame = encode_draco_frame(input, {&input.attributes[0]}, {.scales = {{"curvature", uneven_scale(8, -5, 0, 5)}}});
    EXPECT_NO_THROW(decode_draco_frame(frame.bytes, "curvature:1:levels8/0=-5/255=5"));
    for (const char* header : {
             "curvature:1:levels8/0=-5/254=5",  // the last knot is not the top level
             "curvature:1:levels8/0=-5",         // one knot
             "curvature:1:levels8",
             "curvature:1:levels8/0=5/255=-5",   // values decrease
             "curvature:1:levels8/0=-5/0=0/255=5",  // levels repeat
             "curvature:1:levels8/0=-5/255=nan",
             "curvature:1:levels8/0=-5/255=1e99",
             "curvature:1:levels8/0=-5/255",
             "curvature:1:levels8/0=-5/x=1/255=5",
             "curvature:1:levels0/0=-5/0=5",
             "curvature:1:levels16/0=-5/65535=5",
             "curvature:1:levels9/0=-5/511=5",   // int16 levels, the stream holds uint8
             "curvature:2:levels8/0=-5/255=5",
         }) {
        EXPECT_THROW(decode_draco_frame(frame.bytes, header), InputError) << "'" << header << "'";
    }
    std::string many = "curvature:1:levels8";
    for (int k = 0; k < 65; ++k) {
        many += '/';
        many += std::to_string(k == 64 ? 255 : k);
        many += '=';
        many += std::to_string(k);
    }
    EXPECT_THROW(decode_draco_frame(frame.bytes, many), InputError) << "65 knots";
    // Levels 0..255 in the stream read on a 7-bit scale: past its top.
    EXPECT_THROW(decode_draco_frame(frame.bytes, "curvature:1:levels7/0=-5/127=5"), InputError);
}

TEST(DracoFrame, BadHeadersAreInputErrors)
{
    const TriangleMesh input = with_attributes(test::icosphere(2));
    const api::DracoFrame frame = encode_draco_frame(input, {&input.attributes[0], &input.attributes[2]});
    ASSERT_EQ(frame.attributes_header, "curvature:1:float32q10,direction:3:float32q10");
    EXPECT_NO_THROW(decode_draco_frame(frame.bytes, frame.attributes_header));
    for (const char* header : {
             "",  // names none, the mesh holds two
             "curvature:1:float32q10",  // one too few
             "curvature:1:float32q10,direction:3:float32q10,feature:1:float32",  // one too many
             "curvature:1:float32q10,direction:1:float32q10",  // component count disagrees
             "curvature:1,direction:3:float32q10",  // missing field
             "curvature:1:float32q10:x,direction:3:float32q10",  // extra field
             "curvature:one:float32q10,direction:3:float32q10",  // not a number
             "curvature:1:int8,direction:3:float32q10",  // unknown encoding
             "curvature:1:float32q99,direction:3:float32q10",  // bits out of range
             "curvature:1:float32q,direction:3:float32q10",
             ":1:float32q10,direction:3:float32q10",  // empty name
             "curvature:1:float32q10,",  // empty entry
             "curvature:0:float32q10,direction:3:float32q10",
         }) {
        EXPECT_THROW(decode_draco_frame(frame.bytes, header), InputError) << "'" << header << "'";
    }
}

TEST(DracoFrame, CorruptBytesAreInputErrors)
{
    const TriangleMesh input = with_attributes(test::icosphere(3));
    const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input));
    const std::string& header = frame.attributes_header;
    EXPECT_THROW(decode_draco_frame({}, header), InputError);
    std::vector<std::byte> bad_magic = frame.bytes;
    bad_magic[0] = std::byte{'X'};
    EXPECT_THROW(decode_draco_frame(bad_magic, header), InputError);
    // Every truncation of the stream.
    for (std::size_t length = 0; length < frame.bytes.size(); ++length) {
        const std::vector<std::byte> cut(frame.bytes.begin(), frame.bytes.begin() + std::ptrdiff_t(length));
        EXPECT_THROW(decode_draco_frame(cut, header), InputError) << "length " << length;
    }
    std::mt19937 rng(26);
    std::vector<std::byte> noise(frame.bytes.size());
    for (std::byte& b : noise) b = std::byte(rng() & 0xff);
    EXPECT_THROW(decode_draco_frame(noise, header), InputError);
}

TEST(DracoFrame, FlippedBytesNeverGiveAnInvalidMesh)
{
    // Draco has no checksum: a flipped byte in the payload may still decode. The contract for
    // untrusted bytes is InputError or a mesh that passes validate(), never anything else.
    const TriangleMesh input = with_attributes(test::icosphere(3));
    const api::DracoFrame frame = encode_draco_frame(input, all_attributes(input));
    std::mt19937 rng(7);
    std::size_t rejected = 0;
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<std::byte> bytes = frame.bytes;
        const std::size_t at = rng() % bytes.size();
        bytes[at] ^= std::byte(1u << (rng() % 8));
        try {
            const TriangleMesh m = decode_draco_frame(bytes, frame.attributes_header);
            EXPECT_NO_THROW(validate(m, "flipped"));
            EXPECT_EQ(m.attributes.size(), 3u);
        } catch (const InputError&) {
            ++rejected;
        }
    }
    RecordProperty("rejected", int(rejected));
}

} // namespace
