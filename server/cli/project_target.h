#pragma once
/// \file project_target.h
/// \brief The sequence a project's edits evaluate on, for `render` and `preview`.

#include <filesystem>
#include <optional>
#include <string>

#include "api/project_json.h"
#include "stsculpt/sequence/sequence.h"

namespace stsculpt::cli {

/// The project's target, or `other_target` (--target: the edits on another sequence of as many
/// frames, a full-resolution one edited as a proxy).
/// \throw UsageError for --target with cuts (they name the project's own vertices) or another
///        frame count; InputError when the project's own target no longer matches its frame count
///        or checksum.
SequenceListing project_target(const api::Project& project, const std::filesystem::path& project_file,
                               const std::optional<std::string>& other_target);

} // namespace stsculpt::cli
