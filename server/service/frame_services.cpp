// The frame routes of Services: ETags, and frames encoded as Draco, PLY or OBJ with their
// per-vertex attributes, through the LRU cache (frame_cache.h).
#include <algorithm>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "api/curvature_scale.h"
#include "api/draco_frame.h"
#include "service/frame_cache.h"
#include "service/services.h"
#include "stsculpt/error.h"
#include "stsculpt/features/edited_attributes.h"
#include "stsculpt/geometry/level_of_detail.h"
#include "stsculpt/io/mesh_io.h"

namespace stsculpt::server {

namespace {

[[noreturn]] void bad(const std::string& message) { throw UsageError(message); }

std::string format_label(FrameFormat f)
{
    switch (f) {
    case FrameFormat::draco: return "draco";
    case FrameFormat::ply: return "ply";
    case FrameFormat::obj: return "obj";
    }
    return "?";
}


std::string make_etag(const Animation& a, std::uint64_t revision, const FrameRequest& r)
{
    std::string attrs;
    for (const std::string& n : r.attributes) attrs += (attrs.empty() ? "" : "+") + n;
    if (attrs.empty()) attrs = "none";
    const std::string lod = r.lod_triangles ? "-lod" + std::to_string(r.lod_triangles) : "";
    return "\"" + a.id + "-" + std::to_string(revision) + "-" + std::to_string(r.t) + "-" + (r.edited ? "1" : "0") +
           "-" + attrs + "-" + format_label(r.format) + lod + "\"";
}

void check_frame_request(const Animation& a, const FrameRequest& r)
{
    const std::size_t n = a.frames->frame_count();
    if (r.t >= n)
        throw NotFoundError("frame " + std::to_string(r.t) + " is out of range: the animation has " + std::to_string(n) +
                            " frames (0-based)");
    if (r.format == FrameFormat::obj && !r.attributes.empty())
        bad("OBJ cannot carry per-vertex attributes: ask for application/ply or Draco");
}

/// A preview's ETag: the frame's, marked with the detection's job.
std::string preview_etag(const Animation& a, std::uint64_t revision, const FrameRequest& r, const DetectionPreview& preview)
{
    std::string etag = make_etag(a, revision, r);
    etag.insert(etag.size() - 1, "-preview-" + preview.job);
    return etag;
}

} // namespace

std::string Services::frame_etag(const Principal& p, const std::string& id, const FrameRequest& r)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    check_frame_request(*a, r);
    // A preview's mark whenever read_frame might answer from it (an edited geometry, which it
    // does not, only costs that revalidation a 304).
    const std::shared_ptr<const DetectionPreview> preview = preview_for(*a, r);
    std::lock_guard lock(a->edit_mutex);
    return preview ? preview_etag(*a, a->revision(), r, *preview) : make_etag(*a, a->revision(), r);
}

namespace {

/// The requested attributes, in request order, as float arrays of one frame's vertices.
std::vector<VertexAttribute> attribute_arrays(const std::vector<std::string>& names, std::span<const float> curvature,
                                              std::span<const std::uint8_t> region, std::span<const std::int32_t> feature)
{
    std::vector<VertexAttribute> attributes;
    for (const std::string& name : names) {
        VertexAttribute v{name, 1, {}};
        if (name == "curvature") {
            v.values.assign(curvature.begin(), curvature.end());
        } else if (name == "region") {
            v.values.resize(region.size());
            for (std::size_t i = 0; i < region.size(); ++i) v.values[i] = region[i] ? 1.0f : 0.0f;
        } else {
            // The index into GET .../features, or -1: ids are 31-bit hashes that a float cannot
            // hold exactly, indices are small integers it holds exactly.
            v.values.resize(feature.size());
            for (std::size_t i = 0; i < feature.size(); ++i) v.values[i] = static_cast<float>(feature[i]);
        }
        attributes.push_back(std::move(v));
    }
    return attributes;
}

bool asks_for(const FrameRequest& r, const char* name)
{
    return std::find(r.attributes.begin(), r.attributes.end(), name) != r.attributes.end();
}

} // namespace

std::shared_ptr<const DetectionPreview> Services::preview_for(Animation& a, const FrameRequest& r)
{
    if (r.attributes.empty() || asks_for(r, "feature")) return nullptr;
    std::shared_ptr<const DetectionPreview> preview;
    {
        std::lock_guard l(a.preview_mutex);
        preview = a.detection_preview;
    }
    if (!preview) return nullptr;
    const DetectedFrame* f = preview->find(r.t);
    if (!f || (asks_for(r, "curvature") && !f->diffused)) return nullptr;
    return preview;
}

std::optional<EncodedFrame> Services::read_preview_frame(Animation& a, const DetectionPreview& preview, const FrameRequest& r)
{
    const DetectedFrame& f = *preview.find(r.t);
    std::shared_ptr<const TriangleMesh> mesh;
    EncodedFrame out;
    {
        std::lock_guard lock(a.edit_mutex);
        out.revision = a.revision();
        out.etag = preview_etag(a, out.revision, r, preview);
        if (auto hit = cache_->get(out.etag)) return *hit;
        mesh = r.edited ? a.edits->frame(r.t) : a.frames->frame(r.t)->mesh;
        const std::shared_ptr<const TriangleMesh> input = a.frames->frame(r.t)->mesh;
        if (mesh != input && !same_geometry(*mesh, *input)) return std::nullopt;
    }
    std::vector<VertexAttribute> attributes =
        attribute_arrays(r.attributes, f.diffused ? std::span<const float>(*f.diffused) : std::span<const float>(), f.region, {});
    return encode_frame(std::move(mesh), std::move(attributes), preview.color_range, r, std::move(out));
}

EncodedFrame Services::read_frame(const Principal& p, const std::string& id, const FrameRequest& r)
{
    const std::shared_ptr<Animation> a = animation(p, id);
    check_frame_request(*a, r);
    // While a detection with a playhead runs, its first frames answer without waiting for it.
    if (const std::shared_ptr<const DetectionPreview> preview = preview_for(*a, r))
        if (std::optional<EncodedFrame> f = read_preview_frame(*a, *preview, r)) return *f;
    std::shared_ptr<const TriangleMesh> mesh;
    std::vector<VertexAttribute> attributes;
    // An edited frame whose geometry differs from its input frame's: what its own attributes are
    // computed from, copied under the locks and used after them.
    std::shared_ptr<const TriangleMesh> changed_input;
    std::vector<std::int32_t> input_features;
    std::vector<PaintStroke> input_strokes;
    EditedAttributeOptions edited_options;
    CurvatureColorRange color_range;
    EncodedFrame out;
    {
        // Revision, geometry and attributes are taken under the same locks, so the ETag always
        // names the bytes it comes with.
        std::unique_lock<std::mutex> detect_lock;
        if (!r.attributes.empty()) {
            detect_lock = std::unique_lock(a->detect_mutex);
            ensure_detection(*a);
        }
        std::lock_guard lock(a->edit_mutex);
        out.revision = a->revision();
        out.etag = make_etag(*a, out.revision, r);
        if (auto hit = cache_->get(out.etag)) return *hit;
        mesh = r.edited ? a->edits->frame(r.t) : a->frames->frame(r.t)->mesh;
        if (!r.attributes.empty()) {
            const FeatureDetector& detector = *a->detector;
            if (!detector.has_result())
                throw ConflictError("attributes need a detection: PUT /api/v1/animations/" + a->id + "/detection first");
            const std::shared_ptr<const TriangleMesh> input = a->frames->frame(r.t)->mesh;
            const bool want_feature = asks_for(r, "feature");
            color_range = detector.color_range();
            if (mesh == input || same_geometry(*mesh, *input)) {
                // No edit changed this frame: the detection's own arrays, as they are.
                attributes = attribute_arrays(r.attributes, *detector.diffused_curvature(r.t), detector.region(r.t),
                                              want_feature ? detector.feature_labels(r.t) : std::vector<std::int32_t>{});
            } else {
                changed_input = input;
                if (want_feature) input_features = detector.feature_labels(r.t);
                const std::span<const PaintStroke> strokes = detector.paint_strokes(r.t);
                input_strokes.assign(strokes.begin(), strokes.end());
                edited_options = {.detection = detector.parameters(),
                                  .characteristic_length = detector.characteristic_length(),
                                  .with_curvature = asks_for(r, "curvature"),
                                  .with_region = asks_for(r, "region"),
                                  .with_feature = want_feature};
            }
        }
    }
    if (changed_input) {
        // Computed outside the locks (tens of milliseconds per 50k-vertex frame), then cached with
        // the encoded frame under the ETag of the revision the inputs were copied at.
        const EditedAttributes e = edited_frame_attributes(*mesh, *changed_input, input_features, input_strokes, edited_options);
        attributes = attribute_arrays(r.attributes, e.curvature, e.region, e.feature);
    }
    return encode_frame(std::move(mesh), std::move(attributes), color_range, r, std::move(out));
}

EncodedFrame Services::encode_frame(std::shared_ptr<const TriangleMesh> mesh, std::vector<VertexAttribute> attributes,
                                    const CurvatureColorRange& color_range, const FrameRequest& r, EncodedFrame out)
{
    if (r.lod_triangles && mesh->face_count() > r.lod_triangles) {
        // The proxy keeps a subset of the frame's vertices, so their attributes carry over as they are.
        MeshProxy proxy = simplify_to_budget(*mesh, {.max_triangles = r.lod_triangles});
        for (VertexAttribute& v : attributes) v = carry_to_proxy(proxy, v);
        std::ostringstream header;
        header << "triangles=" << proxy.mesh.face_count() << "; source-triangles=" << proxy.source_triangles
               << "; distance=" << proxy.distance;
        out.lod_header = header.str();
        mesh = std::make_shared<const TriangleMesh>(std::move(proxy.mesh));
    }
    // Encoding runs outside the locks: the mesh is an immutable snapshot.
    std::string body;
    switch (r.format) {
    case FrameFormat::draco: {
        std::vector<const VertexAttribute*> ptrs;
        for (const VertexAttribute& v : attributes) ptrs.push_back(&v);
        api::DracoOptions options{config_.draco_position_bits, config_.draco_attribute_bits, config_.draco_level};
        // Curvature on levels evenly spaced in the colour maps' unit; region and feature indices
        // are integers and travel exactly (draco_frame.h).
        if (config_.draco_attribute_bits > 0)
            if (std::optional<api::LevelScale> scale = api::curvature_scale(color_range, config_.draco_attribute_bits))
                options.scales.emplace_back("curvature", std::move(*scale));
        api::DracoFrame d = api::encode_draco_frame(*mesh, ptrs, options);
        body.assign(reinterpret_cast<const char*>(d.bytes.data()), d.bytes.size());
        out.content_type = "application/vnd.google.draco";
        out.attributes_header = d.attributes_header;
        break;
    }
    case FrameFormat::ply: {
        TriangleMesh m = *mesh;
        for (VertexAttribute& v : attributes) {
            out.attributes_header += (out.attributes_header.empty() ? "" : ",") + v.name + ":1:float32";
            m.set_attribute(std::move(v));
        }
        const std::vector<std::byte> b = encode_mesh(m, MeshFormat::ply);
        body.assign(reinterpret_cast<const char*>(b.data()), b.size());
        out.content_type = "application/ply";
        break;
    }
    case FrameFormat::obj: {
        const std::vector<std::byte> b = encode_mesh(*mesh, MeshFormat::obj);
        body.assign(reinterpret_cast<const char*>(b.data()), b.size());
        out.content_type = "model/obj";
        break;
    }
    }
    out.body = std::make_shared<const std::string>(std::move(body));
    cache_->put(out);
    return out;
}

} // namespace stsculpt::server
