// Fuzz target of one REST route family's JSON body (STSCULPT_FUZZ_ROUTE_<family>): the text parsed
// as the handler parses it (api::parse_json_text), then the parser that the service calls before
// touching any state (server/service/requests.h; for detection, parse_detection_parameters and
// validate as Services::put_detection and `stsculpt detect --params` call them), checked against a
// small animation (8 frames of 100 vertices). Contract: a request, or UsageError (InputError too
// for the paste fields); nothing else.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "api/detection_json.h"
#include "api/json_text.h"
#include "service/requests.h"
#include "stsculpt/error.h"

namespace {

using namespace stsculpt;
using namespace stsculpt::server;

constexpr std::size_t frame_count = 8;
const VertexCountOf vertex_count = [](std::size_t t) {
    if (t >= frame_count) std::abort();  // the parser asked for a frame it had not checked
    return std::size_t{100};
};

void parse(const nlohmann::json& body)
{
#if defined(STSCULPT_FUZZ_ROUTE_detection)
    validate(api::parse_detection_parameters(body, "fuzz"));
#elif defined(STSCULPT_FUZZ_ROUTE_users)
    (void)parse_user_request(body);
#elif defined(STSCULPT_FUZZ_ROUTE_animations)
    (void)parse_animation_request(body);
#elif defined(STSCULPT_FUZZ_ROUTE_paint)
    (void)parse_paint_request(body, frame_count, vertex_count);
#elif defined(STSCULPT_FUZZ_ROUTE_pick)
    (void)parse_pick_request(body, frame_count, vertex_count);
#elif defined(STSCULPT_FUZZ_ROUTE_clips)
    (void)parse_clip_request(body);
#elif defined(STSCULPT_FUZZ_ROUTE_pastes)
    // POST then PATCH, as add_paste and patch_paste call them.
    (void)parse_paste_clip(body, true);
    const PasteParameters first = parse_paste_fields(body, PasteParameters{});
    (void)parse_paste_clip(body, false);
    (void)parse_paste_fields(body, first);
#elif defined(STSCULPT_FUZZ_ROUTE_export)
    (void)parse_export_request(body, frame_count);
#elif defined(STSCULPT_FUZZ_ROUTE_library)
    // POST and PATCH /library/{id} read the same fields: each parser gets every body.
    try {
        (void)parse_library_add_request(body);
    } catch (const UsageError&) {
    }
    (void)parse_library_update_request(body);
#else
#error "define STSCULPT_FUZZ_ROUTE_<family>"
#endif
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    nlohmann::json body;
    try {
        body = api::parse_json_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    } catch (const InputError&) {
        return 0;  // the handler answers 400 before any parser runs
    }
    try {
        parse(body);
    } catch (const UsageError&) {
    } catch (const InputError&) {
    }
    return 0;
}
