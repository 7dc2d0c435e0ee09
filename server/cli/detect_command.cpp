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
    const Arguments a = Arguments::parse(args, {"json", "all", "include-boundary", "include-noise"}, {"params"});
    if (a.positionals().size() != 1) throw UsageError("expected one SEQ argument (a folder or a printf pattern)");
    const DetectionParameters p = load_detection_parameters(a);
    DetectedSequence d(a.positionals()[0]);
    run_detection(d, p, err);
    const auto features = d.detector.features();
    const auto summaries = d.detector.summaries();
    const bool all = a.has("all");
    const api::FeatureListOptions offered{.include_boundary = all || a.has("include-boundary"),
                                          .include_noise = all || a.has("include-noise")};
    if (a.has("json")) {
        out << api::features_json(d.detector, offered).dump(2) << "\n";
        return exit_ok;
    }
    out << d.store.listing().name << ": " << features.size() << " space-time features over "
        << d.detector.frame_count() << " frames (L(M) = " << d.detector.characteristic_length() << ", aggregation "
        << to_string(d.detector.parameters().aggregation.method) << ")\n";
    // Most salient first; the domain's boundary and noise are folded unless --all.
    std::vector<std::size_t> order(features.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return summaries[x].rank < summaries[y].rank; });
    std::size_t boundary = 0, noise = 0;
    for (const FeatureSummary& s : summaries) {
        boundary += s.boundary();
        noise += s.noise && !s.boundary();
    }
    std::size_t listed = 0;
    for (std::size_t i : order) {
        const FeatureSummary& s = summaries[i];
        if ((s.boundary() && !offered.include_boundary) || (s.noise && !offered.include_noise)) continue;
        if (!all && listed == 10) break;
        const SpaceTimeFeature& f = features[i];
        std::size_t closed = 0, vertices = 0;
        for (const FrameFeatureStats& st : f.frames) {
            closed += st.closed;
            vertices = std::max<std::size_t>(vertices, st.vertex_count);
        }
        const std::string& name = d.detector.feature_name(i);
        out << "  " << feature_label(s.kind) << (s.noise ? " (noise)" : "") << (name.empty() ? "" : " \"" + name + "\"")
            << ", feature " << f.id << ": frames " << f.start << "-" << f.end << ", up to " << f.max_parts()
            << (f.max_parts() == 1 ? " part, " : " parts, ") << vertices << " vertices, closed in " << closed << " of "
            << f.frames.size() << " frames, salience " << std::setprecision(3) << s.salience << std::setprecision(6) << "\n";
        ++listed;
    }
    if (!offered.include_boundary || !offered.include_noise)
        out << (offered.include_boundary ? 0 : boundary) << " boundary (the domain's walls) and " << (offered.include_noise ? 0 : noise)
            << " noise features (under " << FeatureCatalogOptions{}.min_span << " frames or " << FeatureCatalogOptions{}.min_vertices
            << " vertices) folded; --all lists every feature\n";
    return exit_ok;
}

int pick_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    const Arguments a = Arguments::parse(args, {"json", "include-boundary"}, {"params", "frame", "vertex"});
    if (a.positionals().size() != 1) throw UsageError("expected one SEQ argument (a folder or a printf pattern)");
    const long long frame = a.required_integer("frame", 0, std::numeric_limits<std::int32_t>::max());
    const long long vertex = a.required_integer("vertex", 0, std::numeric_limits<std::int32_t>::max());
    const DetectionParameters p = load_detection_parameters(a);
    DetectedSequence d(a.positionals()[0]);
    check_frame_and_vertex(d, frame, vertex);
    run_detection(d, p, err);
    const PickResult pick =
        d.detector.pick_vertex(static_cast<std::size_t>(frame), static_cast<std::uint32_t>(vertex));
    const bool include_boundary = a.has("include-boundary");
    if (a.has("json")) {
        out << api::pick_json(pick, d.detector, include_boundary).dump(2) << "\n";
        return exit_ok;
    }
    if (!pick.feature) {
        out << "frame " << frame << ", vertex " << vertex << ": in no feature\n";
    } else {
        const SpaceTimeFeature& f = d.detector.features()[*pick.feature];
        if (d.detector.summaries()[*pick.feature].boundary() && !include_boundary)
            out << "frame " << frame << ", vertex " << vertex << ": in no feature (only the domain's boundary, feature " << f.id
                << "; --include-boundary picks it)\n";
        else
            out << "frame " << frame << ", vertex " << vertex << ": feature " << f.id << ", frames " << f.start << "-" << f.end
                << "\n";
    }
    return exit_ok;
}

} // namespace stsculpt::cli
