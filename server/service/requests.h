#pragma once
/// \file requests.h
/// \brief The JSON bodies of the REST routes whose fields the services read themselves (detection
///        parameters and paste fields have their codecs in api/), parsed and range-checked here
///        before any state is touched, so that each is a pure function of the body and of the few
///        facts it is checked against (a frame count, a frame's vertex count). tests/fuzz fuzzes
///        every one of them through these functions.
///
/// Every parser: \pre none (any JSON value). \throw UsageError naming the field and the problem
/// (HTTP 400), parse_paste_fields also InputError (api::parse_paste_parameters); nothing else.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "storage/library_store.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/features/detection.h"
#include "stsculpt/io/mesh_io.h"
#include "stsculpt/procedural/procedural.h"

namespace stsculpt::server {

/// `POST /users`: {"name"}.
struct UserRequest {
    std::string name;
};
UserRequest parse_user_request(const nlohmann::json& body);

/// `POST /animations`: {"name","source"} or {"name","procedural":{"kind":"plane"|"ocean",...}}.
/// `source` is only checked as a string here (non-empty, at most 4096 bytes, no NUL); where it
/// leads is the caller's to check against the data root. A procedural request is bounded in size
/// and an ocean's parameters are validated by generating a 4 x 4 frame.
struct AnimationRequest {
    std::string name;  ///< empty when not given
    std::variant<std::string, PlaneOptions, OceanOptions> what;  ///< source path or generator
};
AnimationRequest parse_animation_request(const nlohmann::json& body);

/// The vertex count of a frame already checked to exist; called at most once.
using VertexCountOf = std::function<std::size_t(std::size_t frame)>;

/// `POST /animations/{id}/paint`: {"frame","mode","vertices"} or {"frame","mode","center","radius"}.
struct PaintRequest {
    std::size_t frame = 0;
    PaintStroke stroke;
};
PaintRequest parse_paint_request(const nlohmann::json& body, std::size_t frame_count, const VertexCountOf& vertex_count);

/// `POST /animations/{id}/pick`: {"frame","vertex"} or {"frame","ray":{"origin","direction"}}.
struct PickRequest {
    std::size_t frame = 0;
    std::optional<std::uint32_t> vertex;  ///< else the ray
    Vec3f origin, direction;  ///< direction non-zero
    bool include_boundary = false;  ///< offer a boundary feature (hidden by default)
};
PickRequest parse_pick_request(const nlohmann::json& body, std::size_t frame_count, const VertexCountOf& vertex_count);

/// `PUT /animations/{id}/features/{fid}`: {"name": string of at most
/// FeatureDetector::max_feature_name_bytes bytes}; the name.
std::string parse_feature_name_request(const nlohmann::json& body);

/// `POST /clips`: {"animation","features":[id,...],"mode":"copy"|"cut","name"}.
struct ClipRequest {
    std::string animation;
    std::vector<std::uint32_t> features;  ///< non-empty
    bool cut = false;
    std::string name = "clip";
    RepresentationMode representation = RepresentationMode::automatic;
};
ClipRequest parse_clip_request(const nlohmann::json& body);

/// `POST /animations/{id}/pastes` (`clip` required) and `PATCH .../pastes/{pid}` (`clip`
/// optional): "clip" plus the paste fields of api/paste_json.h read over `base`; a given rotation
/// is normalized (the zero quaternion refused).
/// The "clip" field alone, read first so that the caller can take that clip's defaults as `base`.
std::optional<std::string> parse_paste_clip(const nlohmann::json& body, bool required);
PasteParameters parse_paste_fields(const nlohmann::json& body, const PasteParameters& base);

/// `POST /animations/{id}/export`: {"format","frames":[first,last],"edited"}; `format` one with a
/// writer (obj, ply, bobj). \pre frame_count > 0.
struct ExportRequest {
    MeshFormat format = MeshFormat::obj;
    std::size_t first = 0, last = 0;
    bool edited = true;
};
ExportRequest parse_export_request(const nlohmann::json& body, std::size_t frame_count);

/// `POST /library`: {"clip","name","tags":[...],"visibility":"private"|"shared"}.
struct LibraryAddRequest {
    std::string clip;
    std::optional<std::string> name;  ///< the clip's own name when not given
    std::vector<std::string> tags;
    Visibility visibility = Visibility::private_item;
};
LibraryAddRequest parse_library_add_request(const nlohmann::json& body);
/// `PATCH /library/{id}`: name, tags and visibility, at least one of them.
LibraryItemUpdate parse_library_update_request(const nlohmann::json& body);

} // namespace stsculpt::server
