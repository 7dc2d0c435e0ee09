#pragma once
/// \file transport.h
/// \brief What the route handlers use of HTTP: the request's context, JSON and problem answers,
///        the server's one error mapping, bodies read within a limit, event-stream writes.
///
/// Error mapping (map_exception, the one place): UsageError, InputError -> 400 (a client's
/// malformed or mistyped JSON is one of these); AuthError -> 401; ForbiddenError, QuotaError ->
/// 403; NotFoundError -> 404; ConflictError -> 409; TooManyRequestsError -> 429 with Retry-After
/// (http/auth_rate_limiter.h); anything else, a json::exception included, is our bug: 500 with a
/// generic detail, the cause logged. Every error body is `application/problem+json`
/// {"type","title","status","detail"}.

#include <algorithm>
#include <cstdint>
#include <exception>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "api/json_text.h"
#include "service/services.h"

namespace stsculpt::server {

/// Sends bytes as they are, uncompressed, through a content provider that shares them.
void send_uncompressed(httplib::Response& res, std::shared_ptr<const std::string> bytes, std::string type);
void send_uncompressed(httplib::Response& res, std::string bytes, std::string type);

/// The text of every JSON answer: strings that are not UTF-8 are replaced, never thrown.
std::string json_answer_text(const nlohmann::json& j);

struct Context {
    const httplib::Request& req;
    httplib::Response& res;
    Principal who;
    std::vector<std::string> params;

    const std::string& param(std::size_t i) const { return params.at(i); }
    /// The body as JSON. \throw UsageError when empty, InputError when it does not parse.
    nlohmann::json body() const
    {
        if (req.body.empty()) throw UsageError("the request needs a JSON body");
        return api::parse_json_text(req.body, "the body");
    }
    void send(const nlohmann::json& j, int status = 200)
    {
        res.status = status;
        send_uncompressed(res, json_answer_text(j), "application/json");
    }
    /// 201 Created, `Location` naming the new resource: `prefix` and the answer's "id".
    void send_created(const nlohmann::json& j, const std::string& prefix)
    {
        res.set_header("Location", prefix + j.at("id").get<std::string>());
        send(j, 201);
    }
    void send_bytes(const std::vector<std::byte>& b, const std::string& type)
    {
        res.status = 200;
        res.set_content(std::string(reinterpret_cast<const char*>(b.data()), b.size()), type);
    }
    /// Sends `bytes` bytes of an open file in pieces, so that a large file never sits in memory.
    void send_file(std::shared_ptr<std::ifstream> file, std::uint64_t bytes, const std::string& type)
    {
        res.status = 200;
        res.set_content_provider(static_cast<std::size_t>(bytes), type,
                                 [file](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                     std::vector<char> piece(std::min<std::size_t>(length, std::size_t{1} << 20));
                                     file->seekg(static_cast<std::streamoff>(offset));
                                     if (!file->read(piece.data(), static_cast<std::streamsize>(piece.size()))) return false;
                                     return sink.write(piece.data(), piece.size());
                                 });
    }
};

/// A route's handler: the services it calls and the request's context.
using Handler = std::function<void(Services&, Context&)>;

/// The reason phrase of an HTTP status.
const char* status_title(int status);
/// Answers an RFC 9457 problem (401s also carry WWW-Authenticate: Bearer).
void problem(httplib::Response& res, int status, const std::string& detail);
/// The one error mapping of the server (above).
void map_exception(const httplib::Request& req, httplib::Response& res, std::exception_ptr ep);
/// OpenAPI template -> regex: `{name}` matches one path segment; everything else literally.
std::string template_regex(const std::string& path);
/// The token of `Authorization: Bearer T` (scheme matched case-insensitively), else, where the
/// route allows it (`token_in_query`), of `?token=T`; empty when none.
std::string bearer_token(const httplib::Request& req, bool token_in_query);
/// A 0/1 (or false/true) query parameter. \throw UsageError for another value.
bool parse_flag01(const httplib::Request& req, const char* name, bool fallback);
/// Writes one SSE event; false when the client is gone.
bool sse_write(httplib::DataSink& sink, const std::string& text);
/// A handler whose body is read through httplib's content reader, keeping at most `limit` bytes
/// (413 past it, the rest read and dropped so that the connection stays in step).
httplib::Server::HandlerWithContentReader with_bounded_body(httplib::Server::Handler handler, std::size_t limit);

} // namespace stsculpt::server
