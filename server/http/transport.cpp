#include "http/transport.h"

#include <algorithm>
#include <cctype>
#include <iostream>

#include "stsculpt/error.h"

namespace stsculpt::server {

using nlohmann::json;
/// Sends bytes as they are. httplib compresses a body anew for every response, with brotli at its
/// slowest quality when the client accepts it: three.js's 1.5 MB module took 3.6 s per request
/// instead of 0.09 s, and large JSON (a long sequence's feature list) hundreds of milliseconds. A
/// fixed-length content provider is sent uncompressed, ranges included: on loopback that is
/// fastest, and a remote site compresses at its reverse proxy (deploy/nginx/stsculpt.conf).
void send_uncompressed(httplib::Response& res, std::shared_ptr<const std::string> bytes, std::string type)
{
    if (type.empty()) type = "application/octet-stream";
    if (bytes->empty()) {  // a provider needs a length; an empty body is never compressed
        res.set_content(std::string(), type);
        return;
    }
    res.body.clear();  // httplib sends the provider only while the body is empty
    const std::size_t size = bytes->size();
    // The provider shares the bytes: a cached frame is sent without copying it per request.
    res.set_content_provider(size, type,
                             [bytes = std::move(bytes)](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                 return sink.write(bytes->data() + offset, length);
                             });
}

void send_uncompressed(httplib::Response& res, std::string bytes, std::string type)
{
    send_uncompressed(res, std::make_shared<const std::string>(std::move(bytes)), std::move(type));
}

/// The text of every JSON answer (bodies, problem details, event-stream data). Strings in it may
/// quote what a client or a file supplied, which need not be UTF-8: replaced, never thrown, so an
/// error about a binary file can still be reported.
std::string json_answer_text(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }



const char* status_title(int status)
{
    switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 409: return "Conflict";
    case 413: return "Payload Too Large";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    default: return status >= 500 ? "Server Error" : "Client Error";
    }
}

void problem(httplib::Response& res, int status, const std::string& detail)
{
    res.status = status;
    const json j{{"type", "about:blank"}, {"title", status_title(status)}, {"status", status}, {"detail", detail}};
    res.set_content(json_answer_text(j), "application/problem+json");
    if (status == 401) res.set_header("WWW-Authenticate", "Bearer");
}

/// The one error mapping of the server.
void map_exception(const httplib::Request& req, httplib::Response& res, std::exception_ptr ep)
{
    try {
        std::rethrow_exception(ep);
    } catch (const AuthError& e) {
        problem(res, 401, e.what());
    } catch (const TooManyRequestsError& e) {
        problem(res, 429, e.what());
        res.set_header("Retry-After", std::to_string(e.retry_after().count()));
    } catch (const ForbiddenError& e) {
        problem(res, 403, e.what());
    } catch (const NotFoundError& e) {
        problem(res, 404, e.what());
    } catch (const ConflictError& e) {
        problem(res, 409, e.what());
    } catch (const QuotaError& e) {
        // The user's own stored bytes, not the server's disk: a refusal the user can resolve.
        problem(res, 403, e.what());
    } catch (const UsageError& e) {
        problem(res, 400, e.what());
    } catch (const InputError& e) {
        problem(res, 400, e.what());
    } catch (const std::exception& e) {
        // Our own bug, whatever its type (a json::exception included: the client's malformed or
        // mistyped JSON is an InputError or UsageError from the request readers).
        std::cerr << "error: " << req.method << " " << req.path << ": " << e.what() << "\n";
        problem(res, 500, "internal server error (logged)");
    } catch (...) {
        std::cerr << "error: " << req.method << " " << req.path << ": unknown exception\n";
        problem(res, 500, "internal server error (logged)");
    }
}

/// OpenAPI template -> regex: `{name}` matches one path segment; everything else literally.
std::string template_regex(const std::string& path)
{
    std::string out;
    for (std::size_t i = 0; i < path.size(); ++i) {
        const char c = path[i];
        if (c == '{') {
            i = path.find('}', i);
            out += "([^/]+)";
        } else if (std::string(".+*?^$()[]|\\").find(c) != std::string::npos) {
            out += '\\';
            out += c;
        } else {
            out += c;
        }
    }
    return out;
}

std::string bearer_token(const httplib::Request& req, bool token_in_query)
{
    const std::string h = req.get_header_value("Authorization");
    // The scheme's name is case-insensitive (RFC 7235 section 2.1).
    if (h.size() > 7 && h[6] == ' ' && std::equal(h.begin(), h.begin() + 6, "bearer", [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == b; }))
        return h.substr(7);
    if (token_in_query && req.has_param("token")) return req.get_param_value("token");
    return {};
}

bool parse_flag01(const httplib::Request& req, const char* name, bool fallback)
{
    if (!req.has_param(name)) return fallback;
    const std::string v = req.get_param_value(name);
    if (v == "1" || v == "true") return true;
    if (v == "0" || v == "false") return false;
    throw UsageError(std::string("query parameter '") + name + "' must be 0 or 1");
}

/// Writes one SSE event; false when the client is gone.
bool sse_write(httplib::DataSink& sink, const std::string& text)
{
    return sink.is_writable() && sink.write(text.data(), text.size());
}

/// A handler whose body is read through httplib's content reader, keeping at most `limit` bytes.
/// httplib 0.11.4 applies its payload limit to a Content-Length only: a chunked body would grow in
/// memory without bound before any handler ran. Past the limit the rest is still read and dropped,
/// so that the connection stays in step (the next request starts where this body ends; answering
/// early would make httplib parse the unread body as requests), and the answer is 413.
httplib::Server::HandlerWithContentReader with_bounded_body(httplib::Server::Handler handler, std::size_t limit)
{
    return [handler = std::move(handler), limit](const httplib::Request& req, httplib::Response& res,
                                                 const httplib::ContentReader& reader) {
        std::string body;
        bool too_large = false;
        const httplib::ContentReceiver keep = [&](const char* data, std::size_t n) {
            if (too_large || n > limit - body.size()) {
                too_large = true;
                std::string().swap(body);
            } else {
                body.append(data, n);
            }
            return true;
        };
        // Multipart bodies are read whole as bytes too (no route takes a form) and then judged as such.
        const bool complete = req.is_multipart_form_data()
                                  ? reader([](const httplib::MultipartFormData&) { return true; }, keep)
                                  : reader(keep);
        if (too_large || res.status == 413)
            return problem(res, 413, "the body is larger than this server's limit of " + std::to_string(limit) + " bytes");
        if (!complete) return problem(res, 400, "the request body could not be read");
        httplib::Request with_body = req;  // its matches still point into req.path, which outlives it
        with_body.body = std::move(body);
        handler(with_body, res);
    };
}

} // namespace stsculpt::server
