#include "stsculpt/sequence/frame_store.h"

#include <gtest/gtest.h>

#include <atomic>
#include <barrier>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "stsculpt/error.h"
#include "test_meshes.h"

namespace fs = std::filesystem;
using namespace stsculpt;

namespace {

/// A grid whose vertex 0 carries (revision, index, 0): a reader can tell from the geometry alone
/// which frame and which revision a snapshot holds.
TriangleMesh marked_mesh(std::size_t index, std::uint64_t revision, int n = 4)
{
    TriangleMesh m = stsculpt::test::flat_grid(n, 1.0f);
    m.positions[0] = {static_cast<float>(revision), static_cast<float>(index), 0.0f};
    return m;
}

/// OBJ text written by hand, so the test does not depend on the library's writer.
void write_obj(const fs::path& path, const TriangleMesh& m)
{
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr) << path;
    for (const Vec3f& p : m.positions) std::fprintf(f, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    for (const Triangle& t : m.triangles) std::fprintf(f, "f %u %u %u\n", t[0] + 1, t[1] + 1, t[2] + 1);
    std::fclose(f);
}

std::size_t resident_mesh_bytes(const FrameStore& store)
{
    std::size_t sum = 0;
    for (std::size_t i = 0; i < store.frame_count(); ++i)
        if (auto f = store.resident_frame(i)) sum += f->mesh->memory_bytes();
    return sum;
}

VertexAttribute constant_attribute(const std::string& name, std::size_t vertices, float value)
{
    return {name, 1, std::vector<float>(vertices, value)};
}

class FrameStoreDisk : public ::testing::Test {
protected:
    void SetUp() override
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        root_ = fs::temp_directory_path() / ("stsculpt-store-" + std::to_string(::getpid()) + "-" + info->name());
        fs::remove_all(root_);
        fs::create_directories(root_);
    }
    void TearDown() override { fs::remove_all(root_); }

    fs::path frame_path(std::size_t index) const
    {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04zu.obj", index + 1);
        return root_ / name;
    }

    /// Frames numbered 1..count on disk, frame i marked with (0, i, 0).
    void write_frames(std::size_t count, int grid = 4)
    {
        for (std::size_t i = 0; i < count; ++i) write_obj(frame_path(i), marked_mesh(i, 0, grid));
    }

    FrameStore open(std::size_t budget = std::size_t{1} << 30)
    {
        FrameStoreOptions options;
        options.memory_budget_bytes = budget;
        return FrameStore(list_sequence(root_.string()), options);
    }

    fs::path root_;
};

} // namespace

TEST(FrameStoreMemory, FramesArePinnedAndCounted)
{
    std::vector<TriangleMesh> meshes;
    for (std::size_t i = 0; i < 3; ++i) meshes.push_back(marked_mesh(i, 0));
    std::size_t expected_bytes = 0;
    for (const auto& m : meshes) expected_bytes += m.memory_bytes();

    FrameStore store("procedural", std::move(meshes));
    EXPECT_EQ(store.frame_count(), 3u);
    EXPECT_EQ(store.listing().name, "procedural");
    for (std::size_t i = 0; i < 3; ++i) {
        auto f = store.frame(i);
        EXPECT_EQ(f->index, i);
        EXPECT_EQ(f->revision, 0u);
        EXPECT_EQ(f->mesh->positions[0].y, static_cast<float>(i));
    }
    FrameStoreStats s = store.stats();
    EXPECT_EQ(s.loads, 0u);
    EXPECT_EQ(s.hits, 3u);
    EXPECT_EQ(s.resident_frames, 3u);
    EXPECT_EQ(s.resident_bytes, expected_bytes);

    // Nothing in memory can be re-read, so no budget evicts it.
    store.set_memory_budget(0);
    store.evict_all();
    s = store.stats();
    EXPECT_EQ(s.resident_frames, 3u);
    EXPECT_EQ(s.evictions, 0u);
    EXPECT_NE(store.resident_frame(2), nullptr);
}

TEST(FrameStoreMemory, IndexOutOfRangeIsNotFound)
{
    std::vector<TriangleMesh> meshes;
    meshes.push_back(marked_mesh(0, 0));
    FrameStore store("one", std::move(meshes));
    EXPECT_THROW(store.frame(1), NotFoundError);
    EXPECT_THROW(store.resident_frame(7), NotFoundError);
    EXPECT_THROW(store.replace_frame(1, marked_mesh(1, 1)), NotFoundError);
    EXPECT_THROW(store.attach_attribute(1, 0, constant_attribute("c", 16, 0)), NotFoundError);
}

TEST(FrameStoreMemory, AttributesFollowTheRevision)
{
    std::vector<TriangleMesh> meshes;
    meshes.push_back(marked_mesh(0, 0));
    meshes.push_back(marked_mesh(1, 0));
    FrameStore store("two", std::move(meshes));
    const std::size_t vertices = 16;  // a 4 x 4 grid

    auto before = store.frame(1);
    ASSERT_TRUE(store.attach_attribute(1, 0, constant_attribute("curvature", vertices, 2.0f)));
    auto with = store.frame(1);
    ASSERT_NE(with->attribute("curvature"), nullptr);
    EXPECT_EQ(with->attribute("curvature")->values[3], 2.0f);
    EXPECT_EQ(with->mesh, before->mesh);  // a new snapshot, the same geometry
    EXPECT_EQ(before->attribute("curvature"), nullptr);  // snapshots never change

    // Same name replaces; a new name extends.
    ASSERT_TRUE(store.attach_attribute(1, 0, constant_attribute("curvature", vertices, 5.0f)));
    ASSERT_TRUE(store.attach_attribute(1, 0, constant_attribute("region", vertices, 1.0f)));
    auto both = store.frame(1);
    EXPECT_EQ(both->derived.size(), 2u);
    EXPECT_EQ(both->attribute("curvature")->values[0], 5.0f);
    EXPECT_EQ(with->attribute("curvature")->values[0], 2.0f);

    EXPECT_THROW(store.attach_attribute(1, 0, constant_attribute("curvature", vertices + 1, 0)), UsageError);
    EXPECT_THROW(store.attach_attribute(1, 0, VertexAttribute{"zero", 0, {}}), UsageError);

    EXPECT_EQ(store.replace_frame(1, marked_mesh(1, 1, 5)), 1u);
    auto replaced = store.frame(1);
    EXPECT_EQ(replaced->revision, 1u);
    EXPECT_TRUE(replaced->derived.empty());
    EXPECT_EQ(replaced->attribute("curvature"), nullptr);
    EXPECT_EQ(replaced->mesh->vertex_count(), 25u);
    // A result computed on revision 0 must not land on revision 1.
    EXPECT_FALSE(store.attach_attribute(1, 0, constant_attribute("curvature", 25, 1.0f)));
    EXPECT_EQ(store.frame(1)->attribute("curvature"), nullptr);
    EXPECT_TRUE(store.attach_attribute(1, 1, constant_attribute("curvature", 25, 1.0f)));
    EXPECT_EQ(store.replace_frame(1, marked_mesh(1, 2)), 2u);
    // The other frame was never touched.
    EXPECT_EQ(store.frame(0)->revision, 0u);
}

TEST(FrameStoreMemory, DerivedAttributesShadowTheMeshOnes)
{
    TriangleMesh m = marked_mesh(0, 0);
    m.set_attribute({"normal", 3, std::vector<float>(16 * 3, 1.0f)});
    std::vector<TriangleMesh> meshes;
    meshes.push_back(std::move(m));
    FrameStore store("shadow", std::move(meshes));
    auto f = store.frame(0);
    ASSERT_NE(f->attribute("normal"), nullptr);
    EXPECT_EQ(f->attribute("normal")->components, 3);
    EXPECT_EQ(f->attribute("normal")->values[0], 1.0f);
    EXPECT_EQ(f->attribute("missing"), nullptr);

    ASSERT_TRUE(store.attach_attribute(0, 0, {"normal", 3, std::vector<float>(16 * 3, -1.0f)}));
    EXPECT_EQ(store.frame(0)->attribute("normal")->values[0], -1.0f);
    EXPECT_EQ(store.frame(0)->mesh->find_attribute("normal")->values[0], 1.0f);
}

TEST_F(FrameStoreDisk, OpeningReadsNothing)
{
    write_frames(5);
    FrameStore store = open();
    EXPECT_EQ(store.frame_count(), 5u);
    FrameStoreStats s = store.stats();
    EXPECT_EQ(s.loads, 0u);
    EXPECT_EQ(s.resident_frames, 0u);
    EXPECT_EQ(s.resident_bytes, 0u);
    EXPECT_EQ(store.resident_frame(2), nullptr);

    auto f = store.frame(2);
    EXPECT_EQ(f->index, 2u);
    EXPECT_EQ(f->revision, 0u);
    EXPECT_EQ(f->mesh->vertex_count(), 16u);
    EXPECT_EQ(f->mesh->face_count(), 18u);
    EXPECT_EQ(f->mesh->positions[0].y, 2.0f);
    EXPECT_EQ(store.frame(2), f);
    EXPECT_EQ(store.resident_frame(2), f);
    s = store.stats();
    EXPECT_EQ(s.loads, 1u);
    EXPECT_EQ(s.hits, 1u);
    EXPECT_EQ(s.resident_frames, 1u);
    EXPECT_EQ(s.resident_bytes, f->mesh->memory_bytes());
}

TEST_F(FrameStoreDisk, EvictsLeastRecentlyUsedWithinBudget)
{
    write_frames(6);
    // The size of one frame as read; every file has the same shape, so every frame the same size.
    std::size_t frame_bytes = 0;
    {
        FrameStore probe = open();
        for (std::size_t i = 0; i < 6; ++i) probe.frame(i);
        frame_bytes = probe.frame(0)->mesh->memory_bytes();
        ASSERT_EQ(probe.stats().resident_bytes, 6 * frame_bytes);
    }
    const std::size_t budget = frame_bytes * 5 / 2;
    FrameStore store = open(budget);
    auto resident = [&] {
        std::vector<std::size_t> out;
        for (std::size_t i = 0; i < 6; ++i)
            if (store.resident_frame(i)) out.push_back(i);
        return out;
    };
    auto access = [&](std::size_t i) {
        auto f = store.frame(i);
        EXPECT_EQ(f->mesh->positions[0].y, static_cast<float>(i));
        EXPECT_LE(store.stats().resident_bytes, budget);
    };

    EXPECT_EQ(store.stats().demand_bytes, 0u) << "nothing read: not known";
    access(0);
    // One frame read: the others are taken to be as large.
    EXPECT_EQ(store.stats().demand_bytes, 6 * frame_bytes);
    access(1);
    EXPECT_EQ(resident(), (std::vector<std::size_t>{0, 1}));
    access(2);  // three frames do not fit: 0 is the least recently used
    EXPECT_EQ(store.stats().demand_bytes, 6 * frame_bytes) << "an evicted frame still counts";
    EXPECT_EQ(resident(), (std::vector<std::size_t>{1, 2}));
    access(1);  // now 2 is the least recently used
    access(3);
    EXPECT_EQ(resident(), (std::vector<std::size_t>{1, 3}));
    access(0);  // read again
    EXPECT_EQ(resident(), (std::vector<std::size_t>{0, 3}));
    FrameStoreStats s = store.stats();
    EXPECT_EQ(s.loads, 5u);
    EXPECT_EQ(s.hits, 1u);
    EXPECT_EQ(s.evictions, 3u);
    EXPECT_EQ(s.resident_frames, 2u);
    EXPECT_EQ(s.resident_bytes, 2 * frame_bytes);

    std::mt19937 random(7);
    for (int k = 0; k < 200; ++k) {
        access(random() % 6);
        s = store.stats();
        ASSERT_LE(s.resident_frames, 2u);
        ASSERT_EQ(s.resident_bytes, resident_mesh_bytes(store));
        ASSERT_EQ(s.loads, s.evictions + s.resident_frames);  // every read frame is either held or gone
    }

    store.set_memory_budget(frame_bytes);
    EXPECT_EQ(store.stats().resident_frames, 1u);
    store.evict_all();
    EXPECT_EQ(store.stats().resident_frames, 0u);
    EXPECT_EQ(store.stats().resident_bytes, 0u);
    EXPECT_EQ(store.stats().demand_bytes, 6 * frame_bytes) << "evicted frames still count";

    // A frame that gains an attribute demands that much more.
    store.set_memory_budget(10 * frame_bytes);
    const std::shared_ptr<const Frame> three = store.frame(3);
    ASSERT_TRUE(store.attach_attribute(3, three->revision, {"extra", 1, std::vector<float>(16, 1.0f)}));
    EXPECT_GE(store.stats().demand_bytes, 6 * frame_bytes + 16 * sizeof(float));
    EXPECT_LE(store.stats().demand_bytes, 6 * frame_bytes + 16 * sizeof(float) + 256);
}

TEST_F(FrameStoreDisk, AFrameLargerThanTheBudgetIsReturnedButNotKept)
{
    write_frames(2);
    FrameStore store = open(1);
    auto f = store.frame(1);
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->mesh->positions[0].y, 1.0f);
    EXPECT_EQ(store.resident_frame(1), nullptr);
    EXPECT_EQ(store.stats().resident_bytes, 0u);
    EXPECT_EQ(store.stats().evictions, 1u);
}

TEST_F(FrameStoreDisk, PinnedFramesCountButStay)
{
    write_frames(6);
    std::size_t frame_bytes = 0;
    {
        FrameStore probe = open();
        frame_bytes = probe.frame(0)->mesh->memory_bytes();
    }
    const std::size_t budget = frame_bytes * 5 / 2;
    FrameStore store = open(budget);
    TriangleMesh edited = marked_mesh(0, 1);
    const std::size_t edited_bytes = edited.memory_bytes();
    ASSERT_LT(edited_bytes, budget);
    EXPECT_EQ(store.replace_frame(0, std::move(edited)), 1u);
    for (std::size_t i = 1; i < 6; ++i) {
        store.frame(i);
        const FrameStoreStats s = store.stats();
        EXPECT_LE(s.resident_bytes, budget);
        EXPECT_EQ(s.resident_bytes, resident_mesh_bytes(store));
    }
    ASSERT_NE(store.resident_frame(0), nullptr);
    EXPECT_EQ(store.resident_frame(0)->revision, 1u);

    // Over budget with pinned frames alone: everything re-readable goes, the edit stays.
    store.set_memory_budget(0);
    const FrameStoreStats s = store.stats();
    EXPECT_EQ(s.resident_frames, 1u);
    EXPECT_EQ(s.resident_bytes, edited_bytes);
    store.evict_all();
    EXPECT_EQ(store.frame(0)->mesh->positions[0].x, 1.0f);
}

TEST_F(FrameStoreDisk, AttachToAnEvictedFrameIsRefused)
{
    write_frames(2);
    FrameStore store = open();
    auto f = store.frame(0);
    store.evict_all();
    EXPECT_FALSE(store.attach_attribute(0, f->revision, constant_attribute("c", 16, 1)));
    // Re-read frames start again at revision 0 with nothing derived.
    auto again = store.frame(0);
    EXPECT_EQ(again->revision, 0u);
    EXPECT_TRUE(again->derived.empty());
    EXPECT_TRUE(store.attach_attribute(0, 0, constant_attribute("c", 16, 1)));
}

TEST_F(FrameStoreDisk, CorruptFrameThrowsAndIsRetried)
{
    write_frames(3);
    const fs::path bad = frame_path(1);
    std::ofstream(bad, std::ios::trunc) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    FrameStore store = open();
    EXPECT_THROW(store.frame(1), InputError);
    EXPECT_THROW(store.frame(1), InputError);
    EXPECT_EQ(store.resident_frame(1), nullptr);
    EXPECT_EQ(store.stats().loads, 0u);
    EXPECT_EQ(store.frame(0)->mesh->positions[0].y, 0.0f);

    // Every concurrent waiter sees the failure.
    std::atomic<int> failures{0};
    {
        std::vector<std::jthread> readers;
        for (int t = 0; t < 4; ++t)
            readers.emplace_back([&] {
                try {
                    store.frame(1);
                } catch (const InputError&) {
                    ++failures;
                }
            });
    }
    EXPECT_EQ(failures.load(), 4);

    // Nothing was cached, so a repaired file is read on the next call.
    write_obj(bad, marked_mesh(1, 0));
    EXPECT_EQ(store.frame(1)->mesh->positions[0].y, 1.0f);

    fs::remove(frame_path(2));
    EXPECT_THROW(store.frame(2), IoError);
}

TEST_F(FrameStoreDisk, ConcurrentReadersShareOneRead)
{
    write_frames(1, 120);  // large enough that the read takes a while
    FrameStore store = open();
    constexpr int readers = 8;
    std::barrier start(readers);
    std::vector<std::shared_ptr<const Frame>> got(readers);
    {
        std::vector<std::jthread> threads;
        for (int t = 0; t < readers; ++t)
            threads.emplace_back([&, t] {
                start.arrive_and_wait();
                got[t] = store.frame(0);
            });
    }
    for (const auto& f : got) EXPECT_EQ(f, got[0]);
    EXPECT_EQ(got[0]->mesh->vertex_count(), 120u * 120u);
    const FrameStoreStats s = store.stats();
    EXPECT_EQ(s.loads, 1u);
    EXPECT_EQ(s.hits, static_cast<std::uint64_t>(readers - 1));
}

TEST_F(FrameStoreDisk, SnapshotsStayConsistentUnderConcurrentReplaceAndAttach)
{
    constexpr std::size_t frames = 12;
    write_frames(frames);
    std::size_t frame_bytes = 0;
    {
        FrameStore probe = open();
        frame_bytes = probe.frame(0)->mesh->memory_bytes();
    }
    // The six replaced (pinned) frames take 3.4 to 9.4 frames' worth, so reads of the odd frames
    // keep evicting one another.
    FrameStore store = open(frame_bytes * 7);

    constexpr int readers = 8;
    std::atomic<int> readers_left{readers};
    std::atomic<int> inconsistent{0};
    std::atomic<int> unexpected_errors{0};
    std::atomic<std::uint64_t> attached{0};

    auto check = [&](std::size_t i, const Frame& f) {
        const Vec3f marker = f.mesh->positions[0];
        if (f.index != i || marker.y != static_cast<float>(i) || marker.x != static_cast<float>(f.revision))
            ++inconsistent;
        if (const VertexAttribute* a = f.attribute("revision"))
            if (a->values.size() != f.mesh->vertex_count() || a->values[0] != static_cast<float>(f.revision))
                ++inconsistent;
    };

    std::vector<std::jthread> threads;
    for (int t = 0; t < readers; ++t)
        threads.emplace_back([&, t] {
            std::mt19937 random(100 + t);
            try {
                for (int k = 0; k < 3000; ++k) {
                    const std::size_t i = random() % frames;
                    check(i, *store.frame(i));
                    if (auto r = store.resident_frame(i)) check(i, *r);
                }
            } catch (...) {
                ++unexpected_errors;
            }
            --readers_left;
        });
    // A derived-attribute producer racing the writer: it may lose (stale revision, evicted frame),
    // never corrupt a snapshot. It runs as long as the readers do, and at least 200 times.
    threads.emplace_back([&] {
        std::mt19937 random(1);
        try {
            for (int k = 0; k < 200 || readers_left > 0; ++k) {
                const std::size_t i = random() % frames;
                auto f = store.frame(i);
                if (store.attach_attribute(
                        i, f->revision,
                        constant_attribute("revision", f->mesh->vertex_count(), static_cast<float>(f->revision))))
                    ++attached;
            }
        } catch (...) {
            ++unexpected_errors;
        }
    });
    {
        // The only writer, so it knows each frame's next revision. Only even frames are edited (each
        // at least once, first); the odd ones keep being read from disk and evicted. Revisions stay
        // far below 2^24, so the float marker holds them exactly.
        std::vector<std::uint64_t> revision(frames, 0);
        std::mt19937 random(2);
        for (int k = 0; (k < 600 || readers_left > 0) && k < 1'000'000; ++k) {
            const std::size_t i = k < int(frames / 2) ? std::size_t(2 * k) : 2 * (random() % (frames / 2));
            const std::uint64_t next = revision[i] + 1;
            const int grid = 3 + static_cast<int>(next % 3);  // vertex counts change with revisions
            if (store.replace_frame(i, marked_mesh(i, next, grid)) != next) ++inconsistent;
            revision[i] = next;
            std::this_thread::yield();
        }
    }
    threads.clear();

    EXPECT_EQ(inconsistent.load(), 0);
    EXPECT_EQ(unexpected_errors.load(), 0);
    EXPECT_GT(attached.load(), 0u);
    const FrameStoreStats s = store.stats();
    EXPECT_GT(s.evictions, 0u);
    EXPECT_LE(s.resident_frames, frames);
    for (std::size_t i = 0; i < frames; i += 2) EXPECT_NE(store.resident_frame(i), nullptr);  // pinned
}

// Opening is lazy: a thousand frames are listed and none is read (the time it takes is measured in
// tests/bench/frame_store_bench.cpp, BM_OpenThousandFrames, not asserted here).
TEST_F(FrameStoreDisk, AThousandFramesOpenWithoutReadingAny)
{
    constexpr std::size_t frames = 1000;
    for (std::size_t i = 0; i < frames; ++i) {
        std::ofstream out(frame_path(i));
        out << "v 0 " << i << " 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    }
    FrameStore store = open();
    EXPECT_EQ(store.frame_count(), frames);
    EXPECT_EQ(store.stats().loads, 0u);
    EXPECT_EQ(store.listing().frames.back().number, 1000);
    EXPECT_EQ(store.frame(999)->mesh->positions[0].y, 999.0f);
    EXPECT_EQ(store.stats().loads, 1u);
}

TEST(FrameStoreRealData, SplashFrameCarriesItsNormals)
{
    FrameStore store(list_sequence(stsculpt::test::repo_data("splash-flip-32").string()));
    EXPECT_EQ(store.frame_count(), 30u);
    auto f = store.frame(0);
    // The data README gives 11,078 - 13,012 vertices per frame.
    EXPECT_GE(f->mesh->vertex_count(), 11078u);
    EXPECT_LE(f->mesh->vertex_count(), 13012u);
    const VertexAttribute* normal = f->attribute("normal");
    ASSERT_NE(normal, nullptr);
    EXPECT_EQ(normal->components, 3);
    EXPECT_EQ(normal->vertex_count(), f->mesh->vertex_count());
    EXPECT_EQ(store.stats().loads, 1u);
}
