#pragma once
/// \file export.h
/// \brief Writing an edited animation's frames to disk (spec cli.md `render`, rest-api.md
///        "Export"): one mesh file per target frame, for renderers and render farms.

#include <cstddef>
#include <filesystem>
#include <string>

#include "stsculpt/edit/edit_model.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/parallel.h"

namespace stsculpt {

/// The file name of exported frame t: `frame_%04d.obj`, `.ply` or `.bobj.gz` (t is the target
/// frame index, so frames exported by separate range jobs sit side by side in one folder).
/// \throw UsageError for a format with no writer (off, stl).
std::string export_file_name(std::size_t t, MeshFormat format);

/// \brief Evaluates the edited frames first..last (inclusive) and writes each with write_mesh
///        (atomically: a reader never sees a partial file) into `dir`, created when missing.
///
/// The model is not thread-safe, so frames are evaluated one after another on the calling thread;
/// encoding and writing (gzip for bobj) run on `control.threads` workers, a batch of frames at a
/// time. The bytes of a frame depend only on the model's edits and input, never on the range it was
/// exported in or on the thread count, so ranges exported by separate jobs equal one export of the
/// whole range byte for byte.
/// \param control on_progress gets (frames written, last - first + 1); cancel stops before the
///        next batch.
/// \throw UsageError when first > last, last >= model.frame_count(), or the format has no writer;
///        IoError when the folder or a file cannot be written; CancelledError; the model's errors.
/// \post on success every frame of the range is written; on failure the frames already written stay.
void export_frames(EditModel& model, std::size_t first, std::size_t last, MeshFormat format,
                   const std::filesystem::path& dir, const ProgressControl& control = {});

} // namespace stsculpt
