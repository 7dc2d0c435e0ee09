#include <iomanip>
#include <mutex>

#include "api/animation_json.h"
#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "stsculpt/error.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/parallel.h"
#include "stsculpt/sequence/sequence.h"

namespace stsculpt::cli {

int info_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"json"}, {});
    if (a.positionals().size() != 1) throw UsageError("expected one SEQ argument (a folder or a printf pattern)");
    const SequenceListing listing = list_sequence(a.positionals()[0]);

    std::vector<api::FrameCounts> counts(listing.frames.size());
    std::vector<BoundingBox> boxes(listing.frames.size());
    ProgressPrinter progress(err, "reading frames");
    parallel_for(
        listing.frames.size(),
        [&](std::size_t i) {
            const TriangleMesh mesh = read_mesh(listing.frames[i].path);
            counts[i] = {mesh.vertex_count(), mesh.face_count()};
            boxes[i] = mesh.bounding_box();
        },
        {.on_progress = progress.callback()});
    progress.finish();

    BoundingBox bbox;
    for (const BoundingBox& b : boxes) bbox.add(b);

    if (a.has("json")) {
        out << api::animation_json(listing.name, listing, 0, bbox, counts).dump(2) << "\n";
        return exit_ok;
    }
    out << listing.name << ": " << listing.frames.size() << " frames, format " << format_name(listing.format) << "\n";
    if (!listing.gaps.empty()) {
        out << "gaps:";
        for (const SequenceGap& g : listing.gaps) {
            out << " " << g.first;
            if (g.last != g.first) out << "-" << g.last;
        }
        out << "\n";
    }
    out << "bbox: [" << bbox.min.x << ", " << bbox.min.y << ", " << bbox.min.z << "] - [" << bbox.max.x << ", "
        << bbox.max.y << ", " << bbox.max.z << "], L = " << bbox.diagonal() << "\n";
    for (std::size_t i = 0; i < counts.size(); ++i)
        out << "  frame " << std::setw(4) << i << " (" << listing.frames[i].path.filename().string() << "): "
            << counts[i].vertices << " vertices, " << counts[i].faces << " faces\n";
    return exit_ok;
}

} // namespace stsculpt::cli
