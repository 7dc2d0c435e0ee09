#pragma once
/// \file stamp_images.h
/// \brief Stamp images as OpenEXR files and a PNG thumbnail of a clip (backs
///        `stsculpt clip stamps CLIP --out DIR`, see spec/cli.md). Target stsculpt_images, which
///        links OpenImageIO privately: no OpenImageIO type appears here.
///
/// Orientation: a StampImage's row 0 is the bottom of the stamp (v = -half_v), as OpenGL reads
/// back, while image files store the top row first. Writers flip rows and readers flip them back,
/// so a file viewed in any image viewer shows +v up and read_stamp_exr(write_stamp_exr(im)) == im.

#include <filesystem>
#include <vector>

#include "stsculpt/representation/clip.h"

namespace stsculpt {

/// \brief Writes `image` as a 32-bit float OpenEXR file (ZIP compressed, lossless).
///
/// Channel names: "Y" for 1 channel, "R","G","B" for 3 ("A" added for 4; 2 channels are "R","G";
/// 5 to 8 channels are "R","G","B","A" then "c4".."c7").
/// \pre image.width, image.height >= 1; 1 <= image.channels <= 8;
///      image.texels.size() == width * height * channels.
/// \throw UsageError when the preconditions do not hold; IoError when the file cannot be written.
void write_stamp_exr(const std::filesystem::path& path, const StampImage& image);

/// \brief Writes a picture (1, 3 or 4 channels, values in [0, 1], row 0 the bottom) as an 8-bit PNG,
///        as `stsculpt preview` writes its contact sheets.
/// \throw UsageError for a malformed image; IoError when the file cannot be written.
void write_png(const std::filesystem::path& path, const StampImage& image);

/// \brief Reads an image file as float texels, row 0 the bottom: the inverse of write_stamp_exr.
///        Any format OpenImageIO reads works (8-bit formats such as PNG read as values in [0, 1]),
///        which is how tests look at thumbnails.
/// \post channels in the file's order (OpenImageIO puts R, G, B, A first).
/// \throw IoError when the file cannot be opened or decoded.
StampImage read_stamp_exr(const std::filesystem::path& path);

/// \brief Writes an 8-bit RGB PNG of `size` x `size` pixels: an orthographic top view (x right,
///        y up) of the frame with the most surface (largest area) of every feature, framed to their joint extent.
///
/// Mesh frames are drawn as their triangles, coloured from deep to light blue by height (z) over
/// the clip, with flat shading by the face's slope; differential frames as their supported stamp
/// texels placed by their local frame, in grey by the displacement's normal component (mid grey =
/// none, lighter = raised). Where drawings overlap, the higher point wins. The background is a
/// neutral dark grey; a clip with nothing to draw gives a plain background.
/// \pre 1 <= size <= 16384.
/// \throw UsageError for a size out of range; IoError when the file cannot be written.
void write_clip_thumbnail_png(const std::filesystem::path& path, const Clip& clip, int size = 256);

/// \brief Writes every differential frame's stamps and a thumbnail into `dir` (created if needed):
///        `feature<k>_frame<t>_displacement.exr`, `_normal.exr` and `_support.exr`, where k is the
///        feature's index in clip.features and t the frame's index in that feature (both from 0;
///        source frame numbers are in the clip file itself), and `thumbnail.png` (256 pixels).
///        Empty (0 x 0) stamp images are skipped; mesh frames have no stamps.
/// \return the paths written, in the order written (thumbnail last).
/// \throw IoError when the folder or a file cannot be written; UsageError for malformed images.
std::vector<std::filesystem::path> write_clip_stamps(const std::filesystem::path& dir, const Clip& clip);

} // namespace stsculpt
