#include <fstream>
#include <algorithm>
#include <iomanip>
#include <limits>
#include <sstream>

#include "api/detection_json.h"
#include "api/json_text.h"
#include "cli/arguments.h"
#include "cli/cli.h"
#include "cli/commands.h"
#include "cli/detection_input.h"
#include "cli/progress.h"
#include "stsculpt/error.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/io/mesh_io.h"

namespace stsculpt::cli {

DetectionParameters load_detection_parameters(const Arguments& a)
{
    const auto path = a.value("params");
    if (!path) return {};
    const std::vector<std::byte> bytes = read_file_bytes(*path);
    const nlohmann::json body =
        api::parse_json_text(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), *path);
    return api::parse_detection_parameters(body, *path);
}

void check_frame_and_vertex(DetectedSequence& d, long long frame, long long vertex)
{
    const std::size_t frames = d.store.frame_count();
    if (frame < 0 || static_cast<std::size_t>(frame) >= frames)
        throw UsageError("--frame " + std::to_string(frame) + " out of range: the sequence has " + std::to_string(frames) +
                         " frames, numbered from 0");
    const std::size_t vertices = d.store.frame(static_cast<std::size_t>(frame))->mesh->vertex_count();
    if (vertex < 0 || static_cast<std::size_t>(vertex) >= vertices)
        throw NotFoundError("--vertex " + std::to_string(vertex) + " out of range: frame " + std::to_string(frame) +
                            " has " + std::to_string(vertices) + " vertices");
}

void run_detection(DetectedSequence& d, const DetectionParameters& p, std::ostream& err)
{
    ProgressPrinter progress(err, "detecting");
    d.detector.detect(p, {.on_progress = progress.callback()});
    progress.finish();
}

int detect_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"json"}, {"params"});
    if (a.positionals().size() != 1) throw UsageError("expected one SEQ argument (a folder or a printf pattern)");
    const DetectionParameters p = load_detection_parameters(a);
    DetectedSequence d(a.positionals()[0]);
    run_detection(d, p, err);
    const auto features = d.detector.features();
    if (a.has("json")) {
        out << api::features_json(features).dump(2) << "\n";
        return exit_ok;
    }
    out << d.store.listing().name << ": " << features.size() << " space-time features over "
        << d.detector.frame_count() << " frames (L(M) = " << d.detector.characteristic_length() << ")\n";
    std::size_t multi = 0;
    for (const SpaceTimeFeature& f : features) multi += f.end > f.start;
    out << multi << " span more than one frame; the longest:\n";
    std::vector<const SpaceTimeFeature*> longest;
    for (const SpaceTimeFeature& f : features) longest.push_back(&f);
    std::stable_sort(longest.begin(), longest.end(),
                     [](auto* x, auto* y) { return x->end - x->start > y->end - y->start; });
    for (std::size_t i = 0; i < std::min<std::size_t>(10, longest.size()); ++i) {
        const SpaceTimeFeature& f = *longest[i];
        std::size_t closed = 0, vertices = 0;
        for (const FrameFeatureStats& s : f.frames) {
            closed += s.closed;
            vertices = std::max<std::size_t>(vertices, s.vertex_count);
        }
        out << "  feature " << std::setw(10) << f.id << ": frames " << f.start << "-" << f.end << ", up to " << vertices
            << " vertices, closed in " << closed << " of " << f.frames.size() << " frames\n";
    }
    return exit_ok;
}

int pick_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"json"}, {"params", "frame", "vertex"});
    if (a.positionals().size() != 1) throw UsageError("expected one SEQ argument (a folder or a printf pattern)");
    const long long frame = a.required_integer("frame", 0, std::numeric_limits<std::int32_t>::max());
    const long long vertex = a.required_integer("vertex", 0, std::numeric_limits<std::int32_t>::max());
    const DetectionParameters p = load_detection_parameters(a);
    DetectedSequence d(a.positionals()[0]);
    check_frame_and_vertex(d, frame, vertex);
    run_detection(d, p, err);
    const PickResult pick =
        d.detector.pick_vertex(static_cast<std::size_t>(frame), static_cast<std::uint32_t>(vertex));
    if (a.has("json")) {
        out << api::pick_json(pick, d.detector.features()).dump(2) << "\n";
        return exit_ok;
    }
    if (!pick.feature) {
        out << "frame " << frame << ", vertex " << vertex << ": in no feature\n";
    } else {
        const SpaceTimeFeature& f = d.detector.features()[*pick.feature];
        out << "frame " << frame << ", vertex " << vertex << ": feature " << f.id << ", frames " << f.start << "-"
            << f.end << "\n";
    }
    return exit_ok;
}

} // namespace stsculpt::cli
