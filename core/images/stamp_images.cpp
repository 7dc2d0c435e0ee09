// Stamp images and clip thumbnails through OpenImageIO (stamp_images.h).

#include "stsculpt/images/stamp_images.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <system_error>

#include "stsculpt/error.h"

namespace stsculpt {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> channel_names(std::uint32_t channels)
{
    if (channels == 1) return {"Y"};
    std::vector<std::string> names = {"R", "G", "B", "A"};
    names.resize(std::min<std::size_t>(channels, 4));
    for (std::uint32_t c = 4; c < channels; ++c) {
        std::string name = "c";  // appended, not "c" + ...: GCC 12 warns falsely (-Wrestrict) on that
        name += std::to_string(c);
        names.push_back(std::move(name));
    }
    return names;
}

/// Writes `pixels` (top row first, channels interleaved) with OpenImageIO. `format` is the name of
/// the plug-in ("openexr", "png"), so the file's extension does not decide the format.
void write_image(const fs::path& path, const char* format, const OIIO::ImageSpec& spec, const std::vector<float>& pixels)
{
    auto out = OIIO::ImageOutput::create(format);
    if (!out) throw IoError(path.string() + ": OpenImageIO has no " + format + " writer: " + OIIO::geterror());
    if (!out->open(path.string(), spec)) throw IoError(path.string() + ": cannot open for writing: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) {
        const std::string message = out->geterror();
        out->close();
        throw IoError(path.string() + ": cannot write: " + message);
    }
    if (!out->close()) throw IoError(path.string() + ": cannot finish writing: " + out->geterror());
}

/// Flips between StampImage order (row 0 at the bottom) and file order (row 0 at the top); the
/// operation is its own inverse.
std::vector<float> flip_rows(const std::vector<float>& texels, std::uint32_t width, std::uint32_t height, std::uint32_t channels)
{
    std::vector<float> out(texels.size());
    const std::size_t row = std::size_t(width) * channels;
    for (std::uint32_t j = 0; j < height; ++j)
        std::copy_n(texels.begin() + std::ptrdiff_t(j * row), row, out.begin() + std::ptrdiff_t((height - 1 - j) * row));
    return out;
}

// ------------------------------------------------------------------------------------------------
// Thumbnail: a tiny z-buffered triangle rasteriser in pixel coordinates (x right, y down).

struct Canvas {
    int size = 0;
    std::vector<float> rgb;
    std::vector<float> depth;

    explicit Canvas(int s)
        : size(s), rgb(std::size_t(s) * s * 3), depth(std::size_t(s) * s, -std::numeric_limits<float>::infinity())
    {
        // A neutral dark grey, distinct from every colour drawn on it.
        for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = 0.12f;
    }

    struct Corner {
        float x, y, z;
        Vec3f colour;
    };

    /// Fills the pixels whose centres lie inside the triangle (both orientations), interpolating
    /// depth and colour; the larger depth (higher z, seen from above) wins.
    void fill(const Corner& a, const Corner& b, const Corner& c)
    {
        const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        if (!(std::fabs(area) > 1e-12f)) return;
        const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))));
        const int x1 = std::min(size - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
        const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))));
        const int y1 = std::min(size - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const float px = x + 0.5f, py = y + 0.5f;
                const float w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
                const float w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
                const float w2 = 1.0f - w0 - w1;
                if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                const float z = w0 * a.z + w1 * b.z + w2 * c.z;
                const std::size_t p = std::size_t(y) * size + x;
                if (!(z > depth[p])) continue;
                depth[p] = z;
                const Vec3f col = a.colour * w0 + b.colour * w1 + c.colour * w2;
                rgb[3 * p] = col.x;
                rgb[3 * p + 1] = col.y;
                rgb[3 * p + 2] = col.z;
            }
    }
};

/// Maps world x, y to thumbnail pixels: a square window around the drawn extent with a margin.
struct View {
    float min_x = 0, max_y = 0, scale = 1;
    float px(float x) const { return (x - min_x) * scale; }
    float py(float y) const { return (max_y - y) * scale; }
};

/// The stamp-window corners of a differential frame in world coordinates.
std::array<Vec3f, 4> window_corners(const LocalFrame& f)
{
    const Vec3f u = f.tangent * f.half_u, v = f.bitangent * f.half_v;
    return {f.origin - u - v, f.origin + u - v, f.origin + u + v, f.origin - u + v};
}

} // namespace

void write_stamp_exr(const fs::path& path, const StampImage& image)
{
    if (image.width < 1 || image.height < 1 || image.channels < 1 || image.channels > 8)
        throw UsageError("write_stamp_exr: image is " + std::to_string(image.width) + " x " + std::to_string(image.height) + " x " +
                         std::to_string(image.channels) + " (needs at least 1 x 1, 1 to 8 channels)");
    if (image.texels.size() != std::size_t(image.width) * image.height * image.channels)
        throw UsageError("write_stamp_exr: image holds " + std::to_string(image.texels.size()) + " texels, not width x height x channels");
    OIIO::ImageSpec spec(int(image.width), int(image.height), int(image.channels), OIIO::TypeDesc::FLOAT);
    spec.channelnames = channel_names(image.channels);
    spec.alpha_channel = image.channels >= 4 ? 3 : -1;
    spec.attribute("compression", "zip");
    write_image(path, "openexr", spec, flip_rows(image.texels, image.width, image.height, image.channels));
}

void write_png(const fs::path& path, const StampImage& image)
{
    if (image.width < 1 || image.height < 1 || (image.channels != 1 && image.channels != 3 && image.channels != 4) ||
        image.texels.size() != std::size_t(image.width) * image.height * image.channels)
        throw UsageError("write_png: " + path.string() + ": expected a 1, 3 or 4 channel image with one value per texel and channel");
    OIIO::ImageSpec spec(int(image.width), int(image.height), int(image.channels), OIIO::TypeDesc::UINT8);
    write_image(path, "png", spec, flip_rows(image.texels, image.width, image.height, image.channels));
}

StampImage read_stamp_exr(const fs::path& path)
{
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) throw IoError(path.string() + ": cannot open as an image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1 ||
        std::uint64_t(spec.width) * std::uint64_t(spec.height) * std::uint64_t(spec.nchannels) > (std::uint64_t(1) << 28))
        throw IoError(path.string() + ": image size " + std::to_string(spec.width) + " x " + std::to_string(spec.height) + " x " +
                      std::to_string(spec.nchannels) + " is out of range");
    StampImage file_order;
    file_order.width = std::uint32_t(spec.width);
    file_order.height = std::uint32_t(spec.height);
    file_order.channels = std::uint32_t(spec.nchannels);
    file_order.texels.resize(std::size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, file_order.texels.data()))
        throw IoError(path.string() + ": cannot decode: " + in->geterror());
    in->close();
    file_order.texels = flip_rows(file_order.texels, file_order.width, file_order.height, file_order.channels);
    return file_order;
}

namespace {

/// The frame a feature is drawn by: the one with the most surface (a feature's first frame may be
/// a strip with no triangle, and so an empty stamp).
const ClipFrame& thumbnail_frame(const ClipFeature& f)
{
    const ClipFrame* best = &f.frames.front();
    for (const ClipFrame& fr : f.frames)
        if (fr.stats.area > best->stats.area) best = &fr;
    return *best;
}

} // namespace

void write_clip_thumbnail_png(const fs::path& path, const Clip& clip, int size)
{
    if (size < 1 || size > 16384) throw UsageError("write_clip_thumbnail_png: size " + std::to_string(size) + " is outside [1, 16384]");

    // The drawn extent in x, y and the ranges that the colours are scaled by.
    BoundingBox extent;
    float z_min = INFINITY, z_max = -INFINITY, max_abs_dn = 0;
    for (const ClipFeature& f : clip.features) {
        if (f.frames.empty()) continue;
        const ClipFrame& fr = thumbnail_frame(f);
        if (fr.kind != RepresentationKind::differential) {  // a mesh or the stitched part S
            for (const Vec3f& p : fr.mesh.positions) {
                extent.add(p);
                z_min = std::min(z_min, p.z);
                z_max = std::max(z_max, p.z);
            }
        } else {
            const DifferentialRepresentation& d = fr.differential;
            for (const Vec3f& c : window_corners(d.frame)) extent.add(c);
            const StampImage& disp = d.displacement;
            if (disp.channels == 3)
                for (std::size_t i = 2; i < disp.texels.size(); i += 3) max_abs_dn = std::max(max_abs_dn, std::fabs(disp.texels[i]));
        }
    }

    Canvas canvas(size);
    if (!extent.empty()) {
        const Vec3f c = extent.center();
        float span = std::max(extent.max.x - extent.min.x, extent.max.y - extent.min.y) * 1.1f;
        if (!(span > 0)) span = 1;
        View view{c.x - span / 2, c.y + span / 2, float(size) / span};
        const float z_range = z_max > z_min ? z_max - z_min : 1.0f;
        const Vec3f deep{0.05f, 0.18f, 0.42f}, light{0.70f, 0.90f, 1.0f};

        for (const ClipFeature& f : clip.features) {
            if (f.frames.empty()) continue;
            const ClipFrame& fr = thumbnail_frame(f);
            if (fr.kind != RepresentationKind::differential) {
                const TriangleMesh& m = fr.mesh;
                for (const Triangle& t : m.triangles) {
                    if (t[0] >= m.positions.size() || t[1] >= m.positions.size() || t[2] >= m.positions.size()) continue;
                    const Vec3f& a = m.positions[t[0]];
                    const Vec3f& b = m.positions[t[1]];
                    const Vec3f& cc = m.positions[t[2]];
                    // Flat shading by slope makes crowns and droplets read as shapes, not blobs.
                    const Vec3f n = normalized(cross(b - a, cc - a));
                    const float shade = sqrnorm(n) > 0 ? 0.35f + 0.65f * std::fabs(n.z) : 1.0f;
                    auto corner = [&](const Vec3f& p) {
                        const float h = (p.z - z_min) / z_range;
                        return Canvas::Corner{view.px(p.x), view.py(p.y), p.z, (deep + (light - deep) * h) * shade};
                    };
                    canvas.fill(corner(a), corner(b), corner(cc));
                }
            } else {
                const DifferentialRepresentation& d = fr.differential;
                const StampImage& disp = d.displacement;
                const StampImage& sup = d.support;
                if (disp.channels != 3 || disp.width == 0 || disp.height == 0 ||
                    disp.texels.size() != std::size_t(disp.width) * disp.height * 3)
                    continue;
                const bool has_support = sup.channels == 1 && sup.width == disp.width && sup.height == disp.height &&
                                         sup.texels.size() == std::size_t(disp.width) * disp.height;
                const LocalFrame& lf = d.frame;
                const float du = 2 * lf.half_u / float(disp.width), dv = 2 * lf.half_v / float(disp.height);
                for (std::uint32_t j = 0; j < disp.height; ++j)
                    for (std::uint32_t i = 0; i < disp.width; ++i) {
                        if (has_support && !(sup.at(i, j, 0) > 0.5f)) continue;
                        const float dn = disp.at(i, j, 2);
                        const float g = 0.25f + 0.75f * (max_abs_dn > 0 ? 0.5f + 0.5f * dn / max_abs_dn : 0.5f);
                        const float u0 = -lf.half_u + float(i) * du, v0 = -lf.half_v + float(j) * dv;
                        const float z = (lf.origin + lf.tangent * (u0 + du / 2) + lf.bitangent * (v0 + dv / 2) + lf.normal * dn).z;
                        auto corner = [&](float u, float v) {
                            const Vec3f p = lf.origin + lf.tangent * u + lf.bitangent * v;
                            return Canvas::Corner{view.px(p.x), view.py(p.y), z, Vec3f{g, g, g}};
                        };
                        const Canvas::Corner c00 = corner(u0, v0), c10 = corner(u0 + du, v0), c11 = corner(u0 + du, v0 + dv),
                                             c01 = corner(u0, v0 + dv);
                        canvas.fill(c00, c10, c11);
                        canvas.fill(c00, c11, c01);
                    }
            }
        }
    }

    OIIO::ImageSpec spec(size, size, 3, OIIO::TypeDesc::UINT8);
    write_image(path, "png", spec, canvas.rgb);
}

std::vector<fs::path> write_clip_stamps(const fs::path& dir, const Clip& clip)
{
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError(dir.string() + ": cannot create the folder: " + ec.message());
    std::vector<fs::path> written;
    for (std::size_t k = 0; k < clip.features.size(); ++k) {
        const ClipFeature& f = clip.features[k];
        for (std::size_t t = 0; t < f.frames.size(); ++t) {
            const ClipFrame& fr = f.frames[t];
            if (fr.kind != RepresentationKind::differential) continue;
            const std::string stem = "feature" + std::to_string(k) + "_frame" + std::to_string(t) + "_";
            const std::pair<const char*, const StampImage*> images[] = {
                {"displacement", &fr.differential.displacement}, {"normal", &fr.differential.normal}, {"support", &fr.differential.support}};
            for (const auto& [name, image] : images) {
                if (image->width == 0 && image->height == 0) continue;
                const fs::path p = dir / (stem + name + ".exr");
                write_stamp_exr(p, *image);
                written.push_back(p);
            }
        }
    }
    const fs::path thumb = dir / "thumbnail.png";
    write_clip_thumbnail_png(thumb, clip);
    written.push_back(thumb);
    return written;
}

} // namespace stsculpt
