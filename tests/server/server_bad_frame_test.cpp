// A load job that fails on a frame of binary garbage: the job and the animation still answer
// valid JSON that names the file and the problem, whether the garbage is in the frame's bytes
// (quoted by the reader) or in its file name (which the answer must carry without throwing).

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <string>

#include "server_fixture.h"

namespace stsculpt::test {
namespace {

constexpr const char* valid_off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

/// Writes `count` random bytes, all of them outside ASCII so that the OFF header word is binary.
void write_garbage(const fs::path& path, std::size_t count)
{
    std::mt19937 rng(2026);
    std::string bytes(count, '\0');
    for (char& c : bytes) c = static_cast<char>(0x80 + rng() % 0x80);
    std::ofstream(path, std::ios::binary) << bytes;
}

bool printable_ascii(const std::string& s)
{
    for (const char c : s)
        if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) >= 127) return false;
    return true;
}

class ServerBadFrame : public ::testing::Test {
protected:
    void SetUp() override
    {
        data_ = fs::temp_directory_path() / ("stsculpt_bad_frame_" + std::to_string(::getpid()));
        fs::remove_all(data_);
        fs::create_directories(data_ / "garbage");
        std::ofstream(data_ / "garbage" / "frame_0001.off") << valid_off;
        write_garbage(data_ / "garbage" / "frame_0002.off", 400);
        // A Latin-1 file name: not UTF-8, so a JSON answer naming the file needs replacement.
        fs::create_directories(data_ / "latin1");
        std::ofstream(data_ / "latin1" / "caf\xe9_0001.off") << valid_off;
        write_garbage(data_ / "latin1" / "caf\xe9_0002.off", 400);
    }
    void TearDown() override { fs::remove_all(data_); }

    /// Loads `source`, expects the job to fail, and checks both answers carry `problem`.
    void expect_failed_load(TestServer& s, const std::string& source, const std::string& problem)
    {
        auto c = s.client();
        const Reply r = post(*c, "/api/v1/animations", json{{"name", source}, {"source", source}});
        ASSERT_EQ(r.status, 202) << r.raw;
        const std::string id = r.body.value("id", "");

        const json job = wait_job(*c, r.body.value("job", ""));
        ASSERT_TRUE(job.is_object()) << "the job answer is not JSON";
        EXPECT_EQ(job.value("state", ""), "failed") << job.dump();
        const std::string job_error = job.value("error", "");
        EXPECT_NE(job_error.find("_0002.off"), std::string::npos) << job_error;
        EXPECT_NE(job_error.find(problem), std::string::npos) << job_error;
        EXPECT_NE(job_error.find("line 1"), std::string::npos) << job_error;

        const Reply a = get(*c, "/api/v1/animations/" + id);
        EXPECT_EQ(a.status, 200) << a.raw;
        ASSERT_FALSE(a.body.is_discarded()) << "the animation answer is not valid JSON: " << a.raw;
        EXPECT_EQ(a.body.value("state", ""), "failed") << a.raw;
        EXPECT_NE(a.body.value("error", "").find(problem), std::string::npos) << a.raw;
    }

    fs::path data_;
};

TEST_F(ServerBadFrame, BinaryFrameContentIsQuotedAsPrintableText)
{
    TestServer s("bad_frame_content", 4, data_);
    expect_failed_load(s, "garbage", "not an OFF file");
    auto c = s.client();
    const Reply list = get(*c, "/api/v1/animations");
    ASSERT_EQ(list.status, 200) << list.raw;
    // The reader quoted the binary header word with '?' for every byte outside printable ASCII.
    const Reply job_list = get(*c, "/api/v1/animations/" + list.body.at(0).value("id", ""));
    const std::string error = job_list.body.value("error", "");
    EXPECT_TRUE(printable_ascii(error)) << error;
    EXPECT_NE(error.find("the header is '?"), std::string::npos) << error;
}

TEST_F(ServerBadFrame, AFileNameThatIsNotUtf8StillGivesValidJson)
{
    TestServer s("bad_frame_name", 4, data_);
    expect_failed_load(s, "latin1", "not an OFF file");
}

} // namespace
} // namespace stsculpt::test
