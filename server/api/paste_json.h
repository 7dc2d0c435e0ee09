#pragma once
/// \file paste_json.h
/// \brief The paste parameters as JSON (spec rest-api.md "Pastes", proto/openapi.yaml
///        `PasteFields`), one codec for the REST paste routes and the project file's paste edits.
///
///     {"position":[x,y,z],"rotation":[w,x,y,z],"scale":[sx,sy,sz],"start_frame":t,
///      "time_scale":s,"fade_in":n,"fade_out":n,"trajectory":{"<clip frame>":[dx,dy,dz]},
///      "keys":{"position"|"rotation"|"scale"|"weight":
///              {"interpolation":"linear"|"smooth","keys":[[t,value],...]}}}
///
/// Every float is written as the double it converts to exactly, so that it reads back to the same
/// float.

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "stsculpt/edit/edit_model.h"

namespace stsculpt::api {

/// Every field above; "keys" only when a curve has keys or is smooth (and only those curves).
nlohmann::json paste_parameters_json(const PasteParameters& parameters);

/// \brief Reads the paste fields present in `body` over `base` (a PATCH passes the paste's
///        current parameters, a POST or a project file the defaults). A present "trajectory"
///        replaces the whole trajectory, a present curve under "keys" that curve. `scale` may be a
///        single number (a uniform scale).
/// \param field_prefix the path of `body` in its document ("edits[2]"), or "" for a top level
///        body; errors name "PREFIX.FIELD".
/// \throw InputError naming `source` and the field for anything malformed: a field not listed
///        above (callers remove their own fields, such as "clip", first), a wrong type, a
///        non-finite number, a trajectory key that is not a canonical clip frame number, or
///        parameters that validate() refuses.
PasteParameters parse_paste_parameters(const nlohmann::json& body, const PasteParameters& base, std::string_view source,
                                       const std::string& field_prefix);

} // namespace stsculpt::api
