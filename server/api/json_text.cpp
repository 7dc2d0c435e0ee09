#include "api/json_text.h"

#include <string>

#include "stsculpt/error.h"

namespace stsculpt::api {

nlohmann::json parse_json_text(std::string_view text, std::string_view source)
{
    try {
        return nlohmann::json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::parse_error& e) {
        throw InputError(std::string(source), InputLocation::byte(e.byte), std::string("not valid JSON: ") + e.what());
    } catch (const nlohmann::json::out_of_range& e) {
        throw InputError(std::string(source), {}, std::string("not acceptable JSON: ") + e.what());
    }
}

} // namespace stsculpt::api
