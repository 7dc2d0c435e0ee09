// JSON text from outside (server/api/json_text.h): every way text can fail to be a JSON value is
// an InputError naming the source, whatever nlohmann's exception type for it.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <unistd.h>

#include "api/json_text.h"
#include "api/project_json.h"
#include "stsculpt/error.h"

namespace stsculpt {
namespace {

InputError refusal(std::string_view text)
{
    try {
        api::parse_json_text(text, "input.json");
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "accepted: " << text;
    return InputError("", {}, "");
}

TEST(JsonText, ParsesADocument)
{
    const nlohmann::json j = api::parse_json_text(R"({"a":[1,2.5,"x"],"b":null})", "input.json");
    EXPECT_EQ(j["a"][1], 2.5);
    EXPECT_TRUE(j["b"].is_null());
}

TEST(JsonText, SyntaxErrorsNameTheSourceAndTheByte)
{
    const InputError e = refusal(R"({"a":[1,2)");
    EXPECT_EQ(e.source(), "input.json");
    EXPECT_EQ(e.location().kind, InputLocation::Kind::byte_offset);
    EXPECT_EQ(e.location().value, 10u);  // the end of the text, where the array should have closed
    EXPECT_EQ(refusal("").source(), "input.json");
    EXPECT_EQ(refusal("{\"a\":\"\xff\"}").location().kind, InputLocation::Kind::byte_offset);  // not UTF-8
}

// Found by fuzz_project_file: a number beyond the range of a double made nlohmann throw
// out_of_range (not parse_error), which escaped read_project, `detect --params` and the request
// body parser as an exception of the wrong type. The crash input began with "1e400".
TEST(JsonText, NumbersBeyondADoubleAreRefused)
{
    for (const char* text : {"1e400", "-1e400", R"({"gamma":1e400})", "[0, 2E+999]"}) {
        SCOPED_TRACE(text);
        const InputError e = refusal(text);
        EXPECT_EQ(e.source(), "input.json");
        EXPECT_NE(e.problem().find("number overflow"), std::string::npos) << e.what();
    }
}

TEST(JsonText, AProjectFileWithAnOverflowingNumberIsAnInputError)
{
    const auto file = std::filesystem::temp_directory_path() / ("stsculpt_json_text_" + std::to_string(::getpid()) + ".json");
    std::ofstream(file, std::ios::binary) << R"({"format":"stsculpt-project","version":1e400})";
    EXPECT_THROW(api::read_project(file), InputError);
    std::filesystem::remove(file);
}

} // namespace
} // namespace stsculpt
