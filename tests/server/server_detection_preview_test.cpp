// A detection that runs with a playhead (PUT .../detection?playhead=&window=): the answer comes
// once the window's frames are computed, those frames are served with their new region and
// curvature while the rest runs, they equal what the finished detection serves, frames outside
// the window and feature labels wait for the result, and bad playheads are a 400 that changes
// nothing.
#include "server_fixture.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

const VertexAttribute& attribute(const TriangleMesh& m, const char* name)
{
    const VertexAttribute* a = m.find_attribute(name);
    if (!a) throw std::runtime_error(std::string("no ") + name + " attribute");
    return *a;
}

std::string etag_of(const Reply& r) { return r.headers.count("ETag") ? r.headers.find("ETag")->second : ""; }

} // namespace

TEST(ServerDetectionPreview, TheWindowIsServedBeforeTheJobEndsAndEqualsTheResult)
{
    TestServer s("preview");
    auto c = s.client();
    const std::string id = load_and_detect(*c).id;
    const std::string path = "/api/v1/animations/" + id + "/detection";
    const std::string attrs = "attributes=region,curvature&format=ply&edited=0";
    const int t = 12;
    const Reply before = get(*c, frame_path(id, t, attrs));
    ASSERT_EQ(before.status, 200);

    // A beta change diffuses every frame again: 400 steps make each frame take milliseconds, so
    // the 29 frames outside a window of one take far longer than the requests below.
    const json params{{"beta", 400}, {"gamma", 2}};
    const Reply started = put(*c, path + "?playhead=" + std::to_string(t) + "&window=1", params);
    ASSERT_EQ(started.status, 202) << started.raw;
    const std::string job = started.body.value("job", "");
    ASSERT_FALSE(job.empty()) << started.raw;
    EXPECT_EQ(started.body.value("ready_frames", json()), json::array({t})) << started.raw;

    // The window's frame, now: the preview's ETag (so a revalidation of the old bytes is no 304).
    const Reply preview = get(*c, frame_path(id, t, attrs), {{"If-None-Match", etag_of(before)}});
    ASSERT_EQ(preview.status, 200) << preview.raw.substr(0, 200);
    EXPECT_NE(etag_of(preview).find("-preview-" + job), std::string::npos) << etag_of(preview);
    EXPECT_EQ(etag_revision(etag_of(preview)), etag_revision(etag_of(before))) << "the revision moves when the job ends";
    const Reply job_now = get(*c, "/api/v1/jobs/" + job);
    EXPECT_EQ(job_now.body.value("state", ""), "running") << "the job ended before the preview was read; the test's "
                                                             "margin is gone: "
                                                          << job_now.raw;
    EXPECT_EQ(job_now.body.value("ready_frames", json()), json::array({t})) << job_now.raw;

    // Frame t's labels and another frame need the whole detection: they wait for it.
    const Reply labels = get(*c, frame_path(id, t, "attributes=region,feature&format=ply&edited=0"));
    ASSERT_EQ(labels.status, 200);
    EXPECT_EQ(etag_of(labels).find("preview"), std::string::npos) << etag_of(labels);
    EXPECT_EQ(wait_job(*c, job)["state"], "done");
    const Reply other = get(*c, frame_path(id, t + 1, attrs));
    EXPECT_EQ(etag_of(other).find("preview"), std::string::npos) << etag_of(other);

    // What the preview showed is what the finished detection shows.
    const Reply after = get(*c, frame_path(id, t, attrs));
    ASSERT_EQ(after.status, 200);
    EXPECT_EQ(etag_of(after).find("preview"), std::string::npos) << etag_of(after);
    EXPECT_GT(etag_revision(etag_of(after)), etag_revision(etag_of(before)));
    const TriangleMesh shown = parse_ply(preview.raw), done = parse_ply(after.raw), old = parse_ply(before.raw);
    EXPECT_TRUE(attribute(shown, "region").values == attribute(done, "region").values);
    EXPECT_TRUE(attribute(shown, "region").values == attribute(parse_ply(labels.raw), "region").values);
    EXPECT_FALSE(attribute(shown, "region").values == attribute(old, "region").values) << "the change selected the same region";
    // Curvature is clamped to the colour range in force: the old one in the preview, the new one
    // after. Below both ranges' ends the values are the same diffused curvature.
    const std::vector<float>& a = attribute(shown, "curvature").values;
    const std::vector<float>& b = attribute(done, "curvature").values;
    ASSERT_EQ(a.size(), b.size());
    std::size_t same = 0;
    for (std::size_t i = 0; i < a.size(); ++i) same += a[i] == b[i];
    EXPECT_GT(same, a.size() * 9 / 10);
    EXPECT_FALSE(a == attribute(old, "curvature").values) << "400 diffusion steps changed no curvature";
}

TEST(ServerDetectionPreview, WholeWindowsNearestFirstAndBadPlayheadsAreRefused)
{
    TestServer s("preview_bad");
    auto c = s.client();
    const std::string id = load_and_detect(*c).id;
    const std::string path = "/api/v1/animations/" + id + "/detection";
    const json in_force = get(*c, path).body;

    for (const char* bad : {"playhead=30", "playhead=-1", "playhead=abc", "playhead=", "playhead=1&window=0",
                            "playhead=1&window=x", "window=5"})
        expect_problem(put(*c, path + "?" + bad, json{{"gamma", 40}}), 400, bad);
    EXPECT_EQ(get(*c, path).body, in_force) << "a refused playhead changed the detection";

    // A window at the end of the sequence takes the frames nearest to it: the last three. (400
    // diffusion steps make the 27 frames outside it take far longer than the answer waits for
    // them, and the three take well under the request's wait, in a sanitizer build too.)
    const Reply r = put(*c, path + "?playhead=29&window=3", json{{"beta", 400}, {"gamma", 40}});
    ASSERT_EQ(r.status, 202) << r.raw;
    const json expected = json::array({27, 28, 29});
    EXPECT_EQ(r.body.value("ready_frames", json()), expected) << r.raw;
    const json job = wait_job(*c, r.body.value("job", ""));
    ASSERT_EQ(job.value("state", ""), "done");
    EXPECT_EQ(job.value("ready_frames", json()), expected);

    // A window past the frame count is every frame; what is left after it (the linking and the
    // commit) ends within moments, so the answer is the result, as without a playhead.
    const Reply quick = put(*c, path + "?playhead=3&window=1000", json{{"beta", 400}, {"gamma", 35}});
    EXPECT_EQ(quick.status, 200) << quick.raw;
    EXPECT_EQ(get(*c, path).body["gamma"], 35) << get(*c, path).raw;
}
