#pragma once
/// \file json_text.h
/// \brief JSON text from outside (REST request bodies, project files, `--params` files) to a
///        value, with one error for everything that is not acceptable JSON.

#include <string_view>

#include <nlohmann/json.hpp>

namespace stsculpt::api {

/// \brief Parses `text` as one JSON document.
/// \throw InputError naming `source`: at the byte offset where the text stops being JSON, or for
///        a number beyond the range of a double ("1e400", which nlohmann reports as out_of_range
///        rather than as a parse error); nothing else.
nlohmann::json parse_json_text(std::string_view text, std::string_view source);

} // namespace stsculpt::api
