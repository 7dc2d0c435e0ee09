// Fuzz target of the body of PUT /animations/{id}/detection (and `stsculpt detect --params`): the
// JSON text parsed as the handler parses it (api::parse_json_text), then parse_detection_parameters
// and validate, as Services::put_detection calls them. Contract: a parameter set, or InputError /
// UsageError.
#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "api/detection_json.h"
#include "api/json_text.h"
#include "stsculpt/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace stsculpt;
    nlohmann::json body;
    try {
        body = api::parse_json_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    } catch (const InputError&) {
        return 0;  // the handler answers 400 before any parser runs
    }
    try {
        validate(api::parse_detection_parameters(body, "fuzz"));
    } catch (const InputError&) {
    } catch (const UsageError&) {
    }
    return 0;
}
