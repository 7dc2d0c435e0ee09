#include "api/draco_frame.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <cmath>
#include <memory>
#include <optional>
#include <string_view>
#include <type_traits>
#include <utility>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

#include "stsculpt/error.h"

namespace stsculpt::api {

namespace {

constexpr const char* kHeaderSource = "X-Attributes";
constexpr const char* kBytesSource = "draco frame";
// Draco stores the component count in an int8_t and rejects quantisation outside 1..30 bits.
constexpr int kMaxComponents = 127;
constexpr int kMaxQuantizationBits = 30;
constexpr int kMaxScaleBits = 15;
constexpr std::size_t kMaxScaleKnots = 64;

bool valid_attribute_name(std::string_view name)
{
    // The name travels inside a comma- and colon-separated HTTP header: anything else would let one
    // attribute's name read as several entries, or break the header line itself.
    if (name.empty()) return false;
    for (const char c : name)
        if (c == ',' || c == ':' || c <= ' ' || c > '~') return false;
    return true;
}

/// How one attribute travels: integers exactly in the narrowest Draco integer type that holds them
/// (Draco predicts and entropy-codes those losslessly: a 0/1 mask or a small label costs a fraction
/// of a bit per vertex where neighbours agree), anything else as float32, quantised or not.
struct ValueEncoding {
    draco::DataType type = draco::DT_FLOAT32;
    std::string name;
    const LevelScale* scale = nullptr;
};

std::string number_text(float v)
{
    char buffer[32];
    const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, end);
}

/// "levels<bits>/<level>=<value>/...": shortest round-trip decimals, so the receiver's knots are
/// the sender's bit for bit.
std::string scale_encoding_name(const LevelScale& scale)
{
    std::string name = "levels" + std::to_string(scale.bits);
    for (std::size_t k = 0; k < scale.levels.size(); ++k)
        name += '/' + number_text(scale.levels[k]) + '=' + number_text(scale.values[k]);
    return name;
}

/// Linear interpolation on the polyline (from[k], to[k]) at x, clamped to its ends; `from` strictly
/// increasing.
float interpolate(const std::vector<float>& from, const std::vector<float>& to, float x)
{
    if (!(x > from.front())) return to.front();
    if (!(x < from.back())) return to.back();
    const std::size_t k = static_cast<std::size_t>(std::upper_bound(from.begin(), from.end(), x) - from.begin());
    const float a = (x - from[k - 1]) / (from[k] - from[k - 1]);
    return to[k - 1] + a * (to[k] - to[k - 1]);
}

draco::DataType scale_type(const LevelScale& scale) { return scale.bits <= 8 ? draco::DT_UINT8 : draco::DT_INT16; }

ValueEncoding value_encoding(const VertexAttribute& a, int attribute_bits, const LevelScale* scale)
{
    if (scale != nullptr) return {scale_type(*scale), scale_encoding_name(*scale), scale};
    float low = 0, high = 0;
    bool integers = true;
    for (const float v : a.values) {
        if (!(std::isfinite(v) && v == std::nearbyint(v))) {
            integers = false;
            break;
        }
        low = std::min(low, v);
        high = std::max(high, v);
    }
    if (integers && high <= 255.0f && low >= 0.0f) return {draco::DT_UINT8, "uint8"};
    if (integers && high <= 32767.0f && low >= -32768.0f) return {draco::DT_INT16, "int16"};
    // 2^31 as a float: every float below it in magnitude converts to int32 exactly.
    if (integers && high < 2147483648.0f && low >= -2147483648.0f) return {draco::DT_INT32, "int32"};
    return {draco::DT_FLOAT32, attribute_bits > 0 ? "float32q" + std::to_string(attribute_bits) : "float32"};
}

std::string type_name(draco::DataType type)
{
    switch (type) {
    case draco::DT_UINT8: return "uint8";
    case draco::DT_INT16: return "int16";
    case draco::DT_INT32: return "int32";
    default: return "float32";
    }
}

draco::DataType integer_encoding(std::string_view encoding)
{
    if (encoding == "uint8") return draco::DT_UINT8;
    if (encoding == "int16") return draco::DT_INT16;
    if (encoding == "int32") return draco::DT_INT32;
    return draco::DT_INVALID;
}

void check_options(const DracoOptions& options)
{
    if (options.position_bits < 1 || options.position_bits > kMaxQuantizationBits)
        throw UsageError("draco: position_bits must be in 1.." + std::to_string(kMaxQuantizationBits) + ", got " +
                         std::to_string(options.position_bits));
    if (options.attribute_bits < 0 || options.attribute_bits > kMaxQuantizationBits)
        throw UsageError("draco: attribute_bits must be 0 (unquantised) or 1.." +
                         std::to_string(kMaxQuantizationBits) + ", got " + std::to_string(options.attribute_bits));
    if (options.compression_level < 0 || options.compression_level > 10)
        throw UsageError("draco: compression_level must be in 0..10, got " + std::to_string(options.compression_level));
}

const LevelScale* scale_of(const DracoOptions& options, const std::string& name)
{
    for (const auto& [scaled, scale] : options.scales)
        if (scaled == name) return &scale;
    return nullptr;
}

void check_mesh(const TriangleMesh& mesh, const std::vector<const VertexAttribute*>& attributes, const DracoOptions& options)
{
    // Draco reads attribute values and face corners without bounds checks of its own, so a broken
    // mesh would be read out of bounds rather than reported.
    const std::size_t n = mesh.vertex_count();
    // Draco 1.5.5 dereferences the first value while quantising, so an empty mesh would crash it.
    if (n == 0 || mesh.face_count() == 0) throw UsageError("draco: cannot encode a mesh without faces");
    if (n > std::size_t{0xffffffffu}) throw UsageError("draco: more than 2^32 - 1 vertices");
    for (const Vec3f& p : mesh.positions)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw UsageError("draco: mesh has a non-finite position");
    for (const Triangle& t : mesh.triangles)
        if (t[0] >= n || t[1] >= n || t[2] >= n) throw UsageError("draco: face index out of range");
    for (const VertexAttribute* a : attributes) {
        if (a == nullptr) throw UsageError("draco: null attribute");
        if (!valid_attribute_name(a->name))
            throw UsageError("draco: attribute name '" + a->name + "' is empty or contains ',', ':' or non-printable characters");
        if (a->components < 1 || a->components > kMaxComponents)
            throw UsageError("draco: attribute '" + a->name + "' has " + std::to_string(a->components) + " components");
        if (a->values.size() != n * static_cast<std::size_t>(a->components))
            throw UsageError("draco: attribute '" + a->name + "' holds " + std::to_string(a->values.size()) +
                             " values, expected " + std::to_string(n) + " x " + std::to_string(a->components));
        const LevelScale* scale = scale_of(options, a->name);
        if (scale != nullptr && !(scale->valid() && a->components == 1))
            throw UsageError("draco: the scale of attribute '" + a->name + "' is invalid or the attribute has several components");
        // The quantiser's range would be NaN or infinite and every value garbage; a scale has no
        // level for NaN.
        if (options.attribute_bits > 0 || scale != nullptr)
            for (const float v : a->values)
                if (!std::isfinite(v))
                    throw UsageError("draco: attribute '" + a->name + "' has a non-finite value; quantised attributes must be finite");
    }
}

/// Adds an attribute whose value i belongs to point i (identity mapping): Draco then carries each
/// value with its point through every reordering it does. `kept` lists the input vertex of each
/// point, or is empty when points are the input vertices one to one. The values are converted to
/// T, which holds them exactly (value_encoding).
template <typename T>
int add_attribute(draco::Mesh& dm, draco::GeometryAttribute::Type type, draco::DataType data_type, int components,
                  const float* values, std::size_t vertices, const std::vector<std::uint32_t>& kept)
{
    const std::size_t points = kept.empty() ? vertices : kept.size();
    const auto width = static_cast<std::size_t>(components);
    const std::size_t value_bytes = sizeof(T) * width;
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, static_cast<std::uint8_t>(components), data_type, false, static_cast<std::int64_t>(value_bytes), 0);
    const int id = dm.AddAttribute(ga, true, static_cast<draco::AttributeValueIndex::ValueType>(points));
    if (id < 0) throw Error("draco: could not add an attribute");
    draco::DataBuffer& buffer = *dm.attribute(id)->buffer();
    if constexpr (std::is_same_v<T, float>) {
        // With identity mapping and a tight float32 stride the layouts are the same: one bulk copy.
        if (kept.empty()) {
            buffer.Write(0, values, points * value_bytes);
            return id;
        }
    }
    std::vector<T> converted(points * width);
    for (std::size_t p = 0; p < points; ++p) {
        const float* from = values + (kept.empty() ? p : kept[p]) * width;
        for (std::size_t c = 0; c < width; ++c) converted[p * width + c] = static_cast<T>(from[c]);
    }
    buffer.Write(0, converted.data(), converted.size() * sizeof(T));
    return id;
}

int add_generic_attribute(draco::Mesh& dm, const VertexAttribute& a, const ValueEncoding& encoding, std::size_t vertices,
                          const std::vector<std::uint32_t>& kept)
{
    constexpr auto generic = draco::GeometryAttribute::GENERIC;
    const float* values = a.values.data();
    std::vector<float> levels;
    if (encoding.scale != nullptr) {
        levels.resize(a.values.size());
        for (std::size_t i = 0; i < levels.size(); ++i) levels[i] = std::nearbyint(encoding.scale->level_of(a.values[i]));
        values = levels.data();
    }
    switch (encoding.type) {
    case draco::DT_UINT8: return add_attribute<std::uint8_t>(dm, generic, encoding.type, a.components, values, vertices, kept);
    case draco::DT_INT16: return add_attribute<std::int16_t>(dm, generic, encoding.type, a.components, values, vertices, kept);
    case draco::DT_INT32: return add_attribute<std::int32_t>(dm, generic, encoding.type, a.components, values, vertices, kept);
    default: return add_attribute<float>(dm, generic, draco::DT_FLOAT32, a.components, values, vertices, kept);
    }
}

/// The vertices some face uses, in input order, or an empty list when that is all of them.
/// Draco 1.5.5's sequential coder (level 0) writes streams with unused points that its own decoder
/// rejects, and Edgebreaker drops such points anyway: they are left out at every level.
std::vector<std::uint32_t> used_vertices(const TriangleMesh& mesh)
{
    std::vector<std::uint8_t> used(mesh.vertex_count(), 0);
    for (const Triangle& t : mesh.triangles) used[t[0]] = used[t[1]] = used[t[2]] = 1;
    std::vector<std::uint32_t> kept;
    if (std::find(used.begin(), used.end(), 0) == used.end()) return kept;
    for (std::size_t v = 0; v < used.size(); ++v)
        if (used[v]) kept.push_back(static_cast<std::uint32_t>(v));
    return kept;
}

struct HeaderEntry {
    std::string name;
    int components = 0;
    draco::DataType type = draco::DT_FLOAT32;  ///< what the stream must hold for this entry
    std::optional<LevelScale> scale;           ///< the stream holds levels of this scale
};

int parse_int(std::string_view field, std::size_t offset)
{
    int value = 0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
    if (ec != std::errc{} || end != field.data() + field.size() || field.empty())
        throw InputError(kHeaderSource, InputLocation::byte(offset), "'" + std::string(field) + "' is not an integer");
    return value;
}

float parse_float(std::string_view field, std::size_t offset)
{
    float value = 0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
    if (ec != std::errc{} || end != field.data() + field.size() || field.empty() || !std::isfinite(value))
        throw InputError(kHeaderSource, InputLocation::byte(offset), "'" + std::string(field) + "' is not a finite number");
    return value;
}

/// "levels<bits>/<level>=<value>/..." from just after "levels"; `offset` is where that starts.
LevelScale parse_scale(std::string_view text, std::size_t offset)
{
    LevelScale scale;
    std::size_t slash = text.find('/');
    scale.bits = parse_int(text.substr(0, slash), offset);
    if (scale.bits < 1 || scale.bits > kMaxScaleBits)
        throw InputError(kHeaderSource, InputLocation::byte(offset), "scale bits " + std::to_string(scale.bits) + " out of range");
    while (slash != std::string_view::npos) {
        const std::size_t start = slash + 1;
        slash = text.find('/', start);
        const std::string_view knot = text.substr(start, slash == std::string_view::npos ? slash : slash - start);
        const std::size_t equals = knot.find('=');
        if (equals == std::string_view::npos)
            throw InputError(kHeaderSource, InputLocation::byte(offset + start), "knot '" + std::string(knot) + "' is not level=value");
        if (scale.levels.size() == kMaxScaleKnots)
            throw InputError(kHeaderSource, InputLocation::byte(offset + start), "more than " + std::to_string(kMaxScaleKnots) + " knots");
        scale.levels.push_back(parse_float(knot.substr(0, equals), offset + start));
        scale.values.push_back(parse_float(knot.substr(equals + 1), offset + start + equals + 1));
    }
    if (!scale.valid())
        throw InputError(kHeaderSource, InputLocation::byte(offset),
                         "the scale's knots must run from level 0 to " + std::to_string(scale.top_level()) +
                             " with levels and values strictly increasing");
    return scale;
}

std::vector<HeaderEntry> parse_header(const std::string& header)
{
    std::vector<HeaderEntry> entries;
    if (header.empty()) return entries;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = header.find(',', start);
        const std::string_view entry =
            std::string_view(header).substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        const std::size_t c1 = entry.find(':');
        const std::size_t c2 = c1 == std::string_view::npos ? c1 : entry.find(':', c1 + 1);
        if (c2 == std::string_view::npos || entry.find(':', c2 + 1) != std::string_view::npos)
            throw InputError(kHeaderSource, InputLocation::byte(start),
                             "entry '" + std::string(entry) + "' is not name:components:encoding");
        HeaderEntry e;
        e.name = std::string(entry.substr(0, c1));
        if (!valid_attribute_name(e.name))
            throw InputError(kHeaderSource, InputLocation::byte(start), "empty or invalid attribute name");
        e.components = parse_int(entry.substr(c1 + 1, c2 - c1 - 1), start + c1 + 1);
        if (e.components < 1 || e.components > kMaxComponents)
            throw InputError(kHeaderSource, InputLocation::byte(start + c1 + 1),
                             "component count " + std::to_string(e.components) + " out of range");
        const std::string_view encoding = entry.substr(c2 + 1);
        // Only what the encoder writes: the decoder output is float32 either way, but an unknown
        // encoding means the header was not written by encode_draco_frame.
        if (const draco::DataType integer = integer_encoding(encoding); integer != draco::DT_INVALID) {
            e.type = integer;
        } else if (encoding.substr(0, 6) == "levels") {
            e.scale = parse_scale(encoding.substr(6), start + c2 + 7);
            e.type = scale_type(*e.scale);
            if (e.components != 1)
                throw InputError(kHeaderSource, InputLocation::byte(start + c1 + 1), "a scaled attribute has one component");
        } else if (encoding != "float32") {
            if (encoding.substr(0, 8) != "float32q")
                throw InputError(kHeaderSource, InputLocation::byte(start + c2 + 1),
                                 "unknown encoding '" + std::string(encoding) + "'");
            const int bits = parse_int(encoding.substr(8), start + c2 + 9);
            if (bits < 1 || bits > kMaxQuantizationBits)
                throw InputError(kHeaderSource, InputLocation::byte(start + c2 + 9),
                                 "quantisation bits " + std::to_string(bits) + " out of range");
        }
        entries.push_back(std::move(e));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return entries;
}

/// Reads attribute `pa` of every point into `out` as float32, `components` per point; the stream
/// must hold it as `type`.
void read_point_values(const draco::PointAttribute& pa, draco::DataType type, std::size_t points, int components,
                       float* out, const std::string& what)
{
    if (pa.data_type() != type || pa.num_components() != components)
        throw InputError(kBytesSource, {}, what + " is not " + type_name(type) + " x " + std::to_string(components));
    // The decoder fills the attribute buffer itself; its mapping is checked per point so a
    // hostile stream cannot make us read past the values it decoded.
    const std::size_t size = pa.size();
    for (std::size_t i = 0; i < points; ++i) {
        const draco::AttributeValueIndex v = pa.mapped_index(draco::PointIndex(static_cast<std::uint32_t>(i)));
        if (v.value() >= size) throw InputError(kBytesSource, {}, what + " maps a point past its values");
        if (!pa.ConvertValue<float>(v, static_cast<std::int8_t>(components), out + i * static_cast<std::size_t>(components)))
            throw InputError(kBytesSource, {}, what + " does not convert to float32");
    }
}

} // namespace

bool LevelScale::valid() const
{
    if (bits < 1 || bits > kMaxScaleBits || levels.size() != values.size() || levels.size() < 2 ||
        levels.size() > kMaxScaleKnots)
        return false;
    if (levels.front() != 0.0f || levels.back() != static_cast<float>(top_level())) return false;
    for (std::size_t k = 0; k < levels.size(); ++k) {
        if (!std::isfinite(values[k])) return false;
        if (k > 0 && !(levels[k] > levels[k - 1] && values[k] > values[k - 1])) return false;
    }
    return true;
}

float LevelScale::level_of(float value) const { return interpolate(values, levels, value); }

float LevelScale::value_of(float level) const { return interpolate(levels, values, level); }

DracoFrame encode_draco_frame(const TriangleMesh& mesh, const std::vector<const VertexAttribute*>& attributes,
                              const DracoOptions& options)
{
    check_options(options);
    check_mesh(mesh, attributes, options);
    const std::size_t n = mesh.vertex_count();

    // Points are our used vertices one to one, every attribute with identity mapping, and no
    // deduplication: Draco may still reorder (and at non-manifold vertices split) points, but every
    // attribute value moves with its point.
    draco::Mesh dm;
    const std::vector<std::uint32_t> kept = used_vertices(mesh);
    // Point of each input vertex when some are left out (unused ones are never looked up).
    std::vector<std::uint32_t> point_of;
    if (!kept.empty()) {
        point_of.assign(n, 0);
        for (std::size_t p = 0; p < kept.size(); ++p) point_of[kept[p]] = static_cast<std::uint32_t>(p);
    }
    dm.set_num_points(static_cast<draco::PointIndex::ValueType>(kept.empty() ? n : kept.size()));
    static_assert(sizeof(Vec3f) == 3 * sizeof(float), "Vec3f must be three tightly packed floats");
    const int pos_id = add_attribute<float>(dm, draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3,
                                            reinterpret_cast<const float*>(mesh.positions.data()), n, kept);
    dm.attribute(pos_id)->set_unique_id(0);
    // Header entry k is the generic attribute with unique id k + 1; the unique id is stored in the
    // stream, so the decoder (ours or the browser's) finds it whatever order attributes decode in.
    std::vector<ValueEncoding> encodings;
    for (std::size_t k = 0; k < attributes.size(); ++k) {
        const VertexAttribute& a = *attributes[k];
        encodings.push_back(value_encoding(a, options.attribute_bits, scale_of(options, a.name)));
        const int id = add_generic_attribute(dm, a, encodings.back(), n, kept);
        dm.attribute(id)->set_unique_id(static_cast<std::uint32_t>(k + 1));
    }
    dm.SetNumFaces(mesh.face_count());
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
        Triangle t = mesh.triangles[f];
        if (!kept.empty())
            for (std::uint32_t& v : t) v = point_of[v];
        dm.SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)),
                   {draco::PointIndex(t[0]), draco::PointIndex(t[1]), draco::PointIndex(t[2])});
    }

    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
    if (options.attribute_bits > 0)
        encoder.SetAttributeQuantization(draco::GeometryAttribute::GENERIC, options.attribute_bits);
    const int speed = 10 - options.compression_level;
    encoder.SetSpeedOptions(speed, speed);
    draco::EncoderBuffer buffer;
    const draco::Status status = encoder.EncodeMeshToBuffer(dm, &buffer);
    if (!status.ok()) throw Error(std::string("draco: encoding failed: ") + status.error_msg());

    DracoFrame frame;
    frame.bytes.resize(buffer.size());
    if (buffer.size() > 0) std::memcpy(frame.bytes.data(), buffer.data(), buffer.size());
    for (std::size_t k = 0; k < attributes.size(); ++k) {
        if (k > 0) frame.attributes_header += ',';
        frame.attributes_header += attributes[k]->name + ':' + std::to_string(attributes[k]->components) + ':' +
                                   encodings[k].name;
    }
    return frame;
}

TriangleMesh decode_draco_frame(const std::vector<std::byte>& bytes, const std::string& attributes_header)
{
    // The header first: it is cheap to check and a bad one makes the decoded mesh meaningless.
    const std::vector<HeaderEntry> entries = parse_header(attributes_header);

    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok()) throw InputError(kBytesSource, {}, std::string("not a Draco mesh: ") + decoded.status().error_msg());
    const std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
    if (!dm) throw InputError(kBytesSource, {}, "not a Draco mesh");

    const std::size_t points = dm->num_points();
    const draco::PointAttribute* pos = dm->GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (pos == nullptr) throw InputError(kBytesSource, {}, "no position attribute");
    const int generic_count = dm->NumNamedAttributes(draco::GeometryAttribute::GENERIC);
    if (generic_count != static_cast<int>(entries.size()))
        throw InputError(kHeaderSource, {},
                         "names " + std::to_string(entries.size()) + " attributes, the mesh holds " +
                             std::to_string(generic_count));

    TriangleMesh mesh;
    mesh.positions.resize(points);
    read_point_values(*pos, draco::DT_FLOAT32, points, 3, reinterpret_cast<float*>(mesh.positions.data()), "position");
    mesh.triangles.resize(dm->num_faces());
    for (std::uint32_t f = 0; f < dm->num_faces(); ++f) {
        const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
        mesh.triangles[f] = {face[0].value(), face[1].value(), face[2].value()};
    }
    for (std::size_t k = 0; k < entries.size(); ++k) {
        const draco::PointAttribute* pa = dm->GetAttributeByUniqueId(static_cast<std::uint32_t>(k + 1));
        if (pa == nullptr || pa->attribute_type() != draco::GeometryAttribute::GENERIC)
            throw InputError(kBytesSource, {}, "no generic attribute with unique id " + std::to_string(k + 1) +
                                                   " for '" + entries[k].name + "'");
        VertexAttribute a;
        a.name = entries[k].name;
        a.components = entries[k].components;
        a.values.resize(points * static_cast<std::size_t>(a.components));
        if (pa->num_components() != a.components)
            throw InputError(kHeaderSource, {},
                             "'" + a.name + "' has " + std::to_string(a.components) + " components, the mesh " +
                                 std::to_string(pa->num_components()));
        read_point_values(*pa, entries[k].type, points, a.components, a.values.data(), "attribute '" + a.name + "'");
        if (const std::optional<LevelScale>& scale = entries[k].scale) {
            const auto top = static_cast<float>(scale->top_level());
            for (float& v : a.values) {
                if (!(v >= 0 && v <= top))
                    throw InputError(kBytesSource, {}, "attribute '" + a.name + "' holds a level outside 0.." + std::to_string(scale->top_level()));
                v = scale->value_of(v);
            }
        }
        mesh.attributes.push_back(std::move(a));
    }
    // Face indices and finiteness: a stream can be well-formed Draco and still not a valid frame.
    validate(mesh, kBytesSource);
    return mesh;
}

} // namespace stsculpt::api
