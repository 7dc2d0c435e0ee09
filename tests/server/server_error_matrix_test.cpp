// The error matrix of the REST API: for every route of the route table, its success answer and
// each of 400 (bad JSON, wrong types, out of range), 401, 403 (another user's items) and 404
// (unknown ids, frames out of range) that applies to it (409s are the routes' own tests' and the
// contract test's), asserted over HTTP with problem+json bodies whose detail names
// the problem; a status that does not apply says why. A route added to the table without an entry
// here fails the test. Every refused request is checked to leave the server's visible state as it
// was (listings, revisions, histories, pastes, detection parameters, library, jobs).
//
// It runs against both library backends (SQLite, and PostgreSQL through `--library`), which must
// answer alike. Users: alice owns everything under test, bob is the other user, both plain users (the admin
// sees every user's items by design, so it cannot stand for "another user").
#include "server_fixture.h"

#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <variant>

#include "http/route_table.h"
#include "pg_cluster.h"

using namespace stsculpt;
using namespace stsculpt::test;

namespace {

enum class Who { admin, alice, bob, anonymous, wrong_token };

struct Request {
    Who who = Who::alice;
    std::string method;
    std::string path;
    std::string body;
    std::string content_type = "application/json";
    bool stream = false;  ///< an SSE route: read up to the first event, then hang up
};

/// One request and what it must answer: the status and, for a problem, a substring of its detail.
struct Probe {
    std::string label;
    Request request;
    int status = 200;
    std::string detail;
    std::function<void(const Reply&)> then;  ///< e.g. wait for the job a success started
    int or_status = 0;  ///< a success may also answer this (200 or 202 as the work is quick or not)
};

/// A status column of one route: the probes that assert it, or why it does not apply.
struct NotApplicable {
    std::string why;
};
using Column = std::variant<NotApplicable, std::function<std::vector<Probe>()>>;

struct RouteCases {
    Column success, bad_request, unauthorized, forbidden, not_found;
};

/// `column`'s probes and `more`'s.
Column also(const Column& column, std::function<std::vector<Probe>()> more)
{
    const auto first = std::get<1>(column);
    return [first, more] {
        std::vector<Probe> all = first();
        for (Probe& p : more()) all.push_back(std::move(p));
        return all;
    };
}

/// Everything the probes refer to, made once through HTTP.
struct World {
    explicit World(TestServer& server) : s(server) {}
    TestServer& s;
    std::map<Who, std::unique_ptr<httplib::Client>> clients;
    Detected alice_anim;
    std::string bob_anim;  ///< bob's own (procedural) animation
    json clip;  ///< alice's clip
    json stamp_clip;  ///< alice's clip with stamped (differential) frames, for the stamp routes
    std::string clip_file;
    std::string paste;  ///< alice's paste on alice_anim
    std::string job;  ///< alice's finished export job
    std::string private_item, shared_item;  ///< alice's library items

    httplib::Client& client(Who w) { return *clients.at(w); }
    std::string anim() const { return "/api/v1/animations/" + alice_anim.id; }
    std::string clip_id() const { return clip["id"]; }
    std::string stamp_clip_id() const { return stamp_clip["id"]; }
};

Reply send(World& w, const Request& r)
{
    httplib::Client& c = w.client(r.who);
    if (r.stream) {
        Reply out;
        std::string body;
        httplib::Headers headers;
        const auto res = c.Get(
            r.path.c_str(), headers,
            [&](const httplib::Response& response) {
                out.status = response.status;
                out.content_type = response.get_header_value("Content-Type");
                out.headers = response.headers;
                return true;
            },
            [&](const char* data, std::size_t n) {
                body.append(data, n);
                // An event stream ends its first event with a blank line; a problem body is read whole.
                return out.content_type != "text/event-stream" || body.find("\n\n") == std::string::npos;
            });
        if (!res && res.error() != httplib::Error::Canceled) ADD_FAILURE() << "transport error " << static_cast<int>(res.error());
        out.raw = body;
        if (out.content_type.find("json") != std::string::npos) out.body = json::parse(body, nullptr, false);
        return out;
    }
    if (r.method == "GET") return reply_of(c.Get(r.path.c_str()));
    if (r.method == "DELETE") return reply_of(c.Delete(r.path.c_str()));
    if (r.method == "POST") return reply_of(c.Post(r.path.c_str(), r.body, r.content_type.c_str()));
    if (r.method == "PUT") return reply_of(c.Put(r.path.c_str(), r.body, r.content_type.c_str()));
    if (r.method == "PATCH") return reply_of(c.Patch(r.path.c_str(), r.body, r.content_type.c_str()));
    ADD_FAILURE() << "unknown method " << r.method;
    return {};
}

/// What a refused request must not change, as the owner and the admin see it.
json snapshot(World& w)
{
    auto& admin = w.client(Who::admin);
    auto& alice = w.client(Who::alice);
    auto& bob = w.client(Who::bob);
    json s;
    s["animations"] = get(admin, "/api/v1/animations").body;
    for (const std::string& id : {w.alice_anim.id, w.bob_anim}) {
        const std::string base = "/api/v1/animations/" + id;
        s[id] = {{"animation", get(admin, base).body}, {"pastes", get(admin, base + "/pastes").body},
                 {"history", get(admin, base + "/history").body}, {"detection", get(admin, base + "/detection").body},
                 {"features", get(admin, base + "/features").body.size()}};
    }
    s["clip"] = get(alice, "/api/v1/clips/" + w.clip_id()).body;
    s["library_alice"] = get(alice, "/api/v1/library").body;
    s["library_bob"] = get(bob, "/api/v1/library").body;
    s["job"] = get(alice, "/api/v1/jobs/" + w.job).body;
    return s;
}

Request req(Who who, std::string method, std::string path, std::string body = "", std::string type = "application/json")
{
    return {who, std::move(method), std::move(path), std::move(body), std::move(type)};
}
Request req(Who who, std::string method, std::string path, const json& body)
{
    return req(who, std::move(method), std::move(path), body.dump());
}
Request stream(Who who, std::string path)
{
    Request r = req(who, "GET", std::move(path));
    r.stream = true;
    return r;
}

/// Waits for the job a 202 names, so that no background work changes state under later probes.
void wait_for_job(World& w, const Reply& r)
{
    if (r.status == 202 && r.body.contains("job")) wait_job(w.client(Who::admin), r.body["job"]);
}

/// No token and a wrong token on the request, each a 401 naming the token.
std::vector<Probe> unauthorized(Request r)
{
    Request none = r, wrong = r;
    none.who = Who::anonymous;
    wrong.who = Who::wrong_token;
    return {{"no token", none, 401, "token"}, {"wrong token", wrong, 401, "token"}};
}

std::map<std::string, RouteCases> error_matrix(World& w)
{
    using P = std::vector<Probe>;
    const Who A = Who::alice, B = Who::bob;
    const std::string bad_json = "{\"oops\":";
    const NotApplicable no_input{"no body, path number or query parameter to get wrong"};
    const NotApplicable no_owner{"refers to no other user's item"};
    const NotApplicable no_id{"no id in the path"};
    const auto anim = [&w] { return w.anim(); };
    const auto clip = [&w] { return "/api/v1/clips/" + w.clip_id(); };
    const auto job = [&w] { return "/api/v1/jobs/" + w.job; };
    const auto item = [&w] { return "/api/v1/library/" + w.private_item; };
    const auto paste_body = [&w] { return json{{"clip", w.clip_id()}, {"start_frame", 0}}; };

    // The columns every route on an animation id shares: bob is refused, an unknown id is 404.
    const auto on_animation = [=, &w](const std::string& method, const std::string& suffix, const json& body, bool is_stream = false) {
        RouteCases rc;
        const auto make = [=](Who who, const std::string& id) {
            const std::string path = "/api/v1/animations/" + id + suffix;
            return is_stream ? stream(who, path) : (body.is_null() ? req(who, method, path) : req(who, method, path, body));
        };
        rc.unauthorized = [=, &w] { return unauthorized(make(A, w.alice_anim.id)); };
        rc.forbidden = [=, &w] { return P{{"bob on alice's animation", make(B, w.alice_anim.id), 403, "another user"}}; };
        rc.not_found = [=] {
            return P{{"unknown animation", make(A, "anope"), 404, "no animation 'anope'"},
                     {"id not UTF-8", make(A, "%FF"), 404, "no animation"}};
        };
        rc.bad_request = no_input;
        return rc;
    };
    const auto on_clip = [=, &w](const std::string& suffix, bool stamped = false) {
        RouteCases rc;
        const auto id = [stamped, &w] { return stamped ? w.stamp_clip_id() : w.clip_id(); };
        rc.unauthorized = [=] { return unauthorized(req(A, "GET", "/api/v1/clips/" + id() + suffix)); };
        rc.forbidden = [=] { return P{{"bob reads alice's clip", req(B, "GET", "/api/v1/clips/" + id() + suffix), 403, "another user"}}; };
        rc.not_found = [=] { return P{{"unknown clip", req(A, "GET", "/api/v1/clips/cnope" + suffix), 404, "no clip 'cnope'"}}; };
        rc.bad_request = no_input;
        return rc;
    };
    const auto on_job = [=, &w](const std::string& method, const std::string& suffix, bool is_stream = false) {
        RouteCases rc;
        const auto make = [=](Who who, const std::string& id) {
            const std::string path = "/api/v1/jobs/" + id + suffix;
            return is_stream ? stream(who, path) : req(who, method, path);
        };
        rc.unauthorized = [=, &w] { return unauthorized(make(A, w.job)); };
        rc.forbidden = [=, &w] { return P{{"bob on alice's job", make(B, w.job), 403, "another user"}}; };
        rc.not_found = [=] { return P{{"unknown job", make(A, "jnope"), 404, "no job 'jnope'"}}; };
        rc.bad_request = no_input;
        return rc;
    };
    const auto on_item = [=, &w](const std::string& method, const std::string& suffix, const std::string& forbidden_detail = "another user") {
        RouteCases rc;
        rc.unauthorized = [=, &w] { return unauthorized(req(A, method, "/api/v1/library/" + w.private_item + suffix)); };
        rc.forbidden = [=, &w] {
            return P{{"bob on alice's private item", req(B, method, "/api/v1/library/" + w.private_item + suffix), 403,
                      forbidden_detail}};
        };
        rc.not_found = [=] {
            return P{{"unknown item", req(A, method, "/api/v1/library/lnope" + suffix), 404, "no library item 'lnope'"},
                     {"id not UTF-8", req(A, method, "/api/v1/library/%FF" + suffix), 404, "no library item"}};
        };
        rc.bad_request = no_input;
        return rc;
    };

    std::map<std::string, RouteCases> m;

    // ---- service
    m["GET /api/v1/health"] = {[=, &w] { return P{{"health", req(Who::anonymous, "GET", "/api/v1/health"), 200}}; }, no_input,
                               NotApplicable{"needs no token"}, no_owner, no_id};
    m["GET /api/v1/me"] = {[=, &w] { return P{{"me", req(A, "GET", "/api/v1/me"), 200}}; }, no_input,
                           [=, &w] { return unauthorized(req(A, "GET", "/api/v1/me")); }, no_owner, no_id};
    m["GET /api/v1/memory"] = {
        [=, &w] { return P{{"the admin reads it", req(Who::admin, "GET", "/api/v1/memory"), 200}}; }, no_input,
        [=, &w] { return unauthorized(req(Who::admin, "GET", "/api/v1/memory")); },
        [=, &w] { return P{{"a plain user reads it", req(A, "GET", "/api/v1/memory"), 403, "admin"}}; }, no_id};
    m["POST /api/v1/users"] = {
        [=, &w] { return P{{"admin creates carol", req(Who::admin, "POST", "/api/v1/users", json{{"name", "carol"}}), 201}}; },
        [=, &w] {
            return P{{"bad JSON", req(Who::admin, "POST", "/api/v1/users", bad_json), 400, "not valid JSON"},
                     {"name not a string", req(Who::admin, "POST", "/api/v1/users", json{{"name", 7}}), 400, "'name'"},
                     {"empty name", req(Who::admin, "POST", "/api/v1/users", json{{"name", ""}}), 400, "user name"},
                     {"name with a slash", req(Who::admin, "POST", "/api/v1/users", json{{"name", "a/b"}}), 400, "user name"},
                     {"unknown field", req(Who::admin, "POST", "/api/v1/users", json{{"name", "dan"}, {"admin", true}}), 400,
                      "unknown field 'admin'"}};
        },
        [=, &w] { return unauthorized(req(Who::admin, "POST", "/api/v1/users", json{{"name", "erin"}})); },
        [=, &w] { return P{{"a plain user creates a user", req(A, "POST", "/api/v1/users", json{{"name", "frank"}}), 403, "admin"}}; },
        no_id};

    // ---- animations
    m["POST /api/v1/animations"] = {
        [=, &w] {
            return P{{"procedural plane", req(A, "POST", "/api/v1/animations",
                                              json{{"procedural", {{"kind", "plane"}, {"resolution", 4}, {"frames", 2}}}}),
                      202, "", [&w](const Reply& r) { wait_for_job(w, r); }}};
        },
        [=, &w] {
            return P{{"bad JSON", req(A, "POST", "/api/v1/animations", bad_json), 400, "not valid JSON"},
                     {"source not a string", req(A, "POST", "/api/v1/animations", json{{"source", 3}}), 400, "'source'"},
                     {"no source", req(A, "POST", "/api/v1/animations", json{{"name", "x"}}), 400, "'source'"},
                     {"missing folder", req(A, "POST", "/api/v1/animations", json{{"source", "no-such-folder"}}), 400, "no-such-folder"},
                     {"resolution out of range", req(A, "POST", "/api/v1/animations", json{{"procedural", {{"kind", "plane"}, {"resolution", 1}}}}),
                      400, "procedural.resolution"},
                     {"frames not an integer", req(A, "POST", "/api/v1/animations", json{{"procedural", {{"kind", "plane"}, {"frames", 2.5}}}}),
                      400, "procedural.frames"}};
        },
        [=, &w] { return unauthorized(req(A, "POST", "/api/v1/animations", json{{"source", "splash-flip-32"}})); },
        [=, &w] {
            return P{{"dot-dot out of the data root", req(A, "POST", "/api/v1/animations", json{{"source", "../outside"}}), 403, "outside"},
                     {"symlink out of the data root", req(A, "POST", "/api/v1/animations", json{{"source", "escape/splash-flip-32"}}), 403,
                      "outside"}};
        },
        no_id};
    m["GET /api/v1/animations"] = {[=, &w] { return P{{"list", req(A, "GET", "/api/v1/animations"), 200, "", [&w](const Reply& r) {
                                                      // Only alice's own: bob's animation is not listed.
                                                      for (const json& a : r.body) EXPECT_EQ(a["owner"], "alice") << r.raw;
                                                  }}}; },
                                   no_input, [=, &w] { return unauthorized(req(A, "GET", "/api/v1/animations")); },
                                   NotApplicable{"lists only the caller's own animations (checked by its success probe)"}, no_id};
    {
        RouteCases rc = on_animation("GET", "", json());
        rc.success = [=, &w] { return P{{"get", req(A, "GET", anim()), 200}}; };
        m["GET /api/v1/animations/{id}"] = rc;
    }
    {
        RouteCases rc = on_animation("DELETE", "", json());
        rc.success = [=, &w] {
            const Reply made = post(w.client(A), "/api/v1/animations",
                                    json{{"procedural", {{"kind", "plane"}, {"resolution", 4}, {"frames", 2}}}});
            wait_for_job(w, made);
            const std::string id = made.body.value("id", "");
            return P{{"delete a throwaway", req(A, "DELETE", "/api/v1/animations/" + id), 204, "", [&w, id](const Reply&) {
                          EXPECT_EQ(get(w.client(Who::alice), "/api/v1/animations/" + id).status, 404);
                      }}};
        };
        m["DELETE /api/v1/animations/{id}"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/frames/0", json());
        rc.success = [=, &w] { return P{{"frame 0 as PLY", req(A, "GET", anim() + "/frames/0?format=ply"), 200}}; };
        rc.bad_request = [=, &w] {
            return P{{"t not a number", req(A, "GET", anim() + "/frames/x"), 400, "frame 'x'"},
                     {"bad format", req(A, "GET", anim() + "/frames/0?format=stl"), 400, "'format'"},
                     {"bad edited", req(A, "GET", anim() + "/frames/0?edited=2"), 400, "'edited'"},
                     {"bad attribute", req(A, "GET", anim() + "/frames/0?attributes=colour"), 400, "colour"},
                     {"attributes in OBJ", req(A, "GET", anim() + "/frames/0?format=obj&attributes=region"), 400, "OBJ"},
                     {"zero lod", req(A, "GET", anim() + "/frames/0?lod=0"), 400, "'lod'"}};
        };
        rc.not_found = also(rc.not_found, [=, &w] { return P{{"t out of range", req(A, "GET", anim() + "/frames/30"), 404, "out of range"}}; });
        m["GET /api/v1/animations/{id}/frames/{t}"] = rc;
    }

    // ---- detection
    {
        RouteCases rc = on_animation("PUT", "/detection", json::object());
        rc.success = [=, &w] {
            return P{{"detect again with defaults", req(A, "PUT", anim() + "/detection", json::object()), 200, "",
                      [&w](const Reply& r) { wait_for_job(w, r); }, 202}};
        };
        rc.bad_request = [=, &w] {
            return P{{"bad JSON", req(A, "PUT", anim() + "/detection", bad_json), 400, "not valid JSON"},
                     {"beta not a number", req(A, "PUT", anim() + "/detection", json{{"beta", "ten"}}), 400, "beta"},
                     {"lambda out of range", req(A, "PUT", anim() + "/detection", json{{"lambda", 3}}), 400, "lambda"},
                     {"unknown field", req(A, "PUT", anim() + "/detection", json{{"typo", 1}}), 400, "typo"},
                     {"not an object", req(A, "PUT", anim() + "/detection", json::array()), 400, "object"}};
        };
        m["PUT /api/v1/animations/{id}/detection"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/detection", json());
        rc.success = [=, &w] { return P{{"parameters", req(A, "GET", anim() + "/detection"), 200}}; };
        m["GET /api/v1/animations/{id}/detection"] = rc;
    }
    {
        const json stroke = {{"frame", 1}, {"vertices", {0}}, {"mode", "remove"}};
        RouteCases rc = on_animation("POST", "/paint", stroke);
        rc.success = [=, &w] { return P{{"paint", req(A, "POST", anim() + "/paint", stroke), 200}}; };
        rc.bad_request = [=, &w] {
            return P{{"bad JSON", req(A, "POST", anim() + "/paint", bad_json), 400, "not valid JSON"},
                     {"frame not an integer", req(A, "POST", anim() + "/paint", json{{"frame", "1"}, {"vertices", {0}}}), 400, "'frame'"},
                     {"negative vertex", req(A, "POST", anim() + "/paint", json{{"frame", 1}, {"vertices", {-1}}}), 400, "vertices[]"},
                     {"bad mode", req(A, "POST", anim() + "/paint", json{{"frame", 1}, {"vertices", {0}}, {"mode", "xor"}}), 400, "'mode'"},
                     {"zero radius", req(A, "POST", anim() + "/paint", json{{"frame", 1}, {"center", {0, 0, 0}}, {"radius", 0}}), 400,
                      "'radius'"}};
        };
        rc.not_found = also(rc.not_found, [=, &w] {
            return P{{"frame out of range", req(A, "POST", anim() + "/paint", json{{"frame", 30}, {"vertices", {0}}}), 404, "out of range"}};
        });
        m["POST /api/v1/animations/{id}/paint"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/features", json());
        rc.success = [=, &w] { return P{{"features", req(A, "GET", anim() + "/features"), 200}}; };
        m["GET /api/v1/animations/{id}/features"] = rc;
    }
    {
        // 401 and 403 come before the feature is looked at, so any id serves them.
        RouteCases rc = on_animation("PATCH", "/features/1", json{{"name", "wake"}});
        const auto feature = [&w] { return "/features/" + std::to_string(w.alice_anim.feature); };
        rc.success = [=, &w] { return P{{"name a feature", req(A, "PATCH", anim() + feature(), json{{"name", "wake"}}), 200}}; };
        rc.bad_request = [=, &w] {
            return P{{"bad JSON", req(A, "PATCH", anim() + feature(), bad_json), 400, "not valid JSON"},
                     {"name not a string", req(A, "PATCH", anim() + feature(), json{{"name", 3}}), 400, "'name'"},
                     {"no name", req(A, "PATCH", anim() + feature(), json::object()), 400, "'name'"},
                     {"name too long", req(A, "PATCH", anim() + feature(), json{{"name", std::string(201, 'x')}}), 400, "'name'"},
                     {"unknown field", req(A, "PATCH", anim() + feature(), json{{"name", "x"}, {"colour", 1}}), 400, "colour"}};
        };
        rc.not_found = [=, &w] {
            return P{{"unknown animation", req(A, "PATCH", "/api/v1/animations/anope/features/1", json{{"name", "x"}}), 404,
                      "no animation 'anope'"},
                     {"unknown feature", req(A, "PATCH", anim() + "/features/2147483647", json{{"name", "x"}}), 404, "no feature"},
                     {"feature not a number", req(A, "PATCH", anim() + "/features/x", json{{"name", "x"}}), 404, "no feature"}};
        };
        m["PATCH /api/v1/animations/{id}/features/{fid}"] = rc;
    }
    {
        const json pick = {{"frame", 0}, {"vertex", 0}};
        RouteCases rc = on_animation("POST", "/pick", pick);
        rc.success = [=, &w] {
            return P{{"pick by vertex", req(A, "POST", anim() + "/pick", json{{"frame", w.alice_anim.frame}, {"vertex", w.alice_anim.vertex}}), 200}};
        };
        rc.bad_request = [=, &w] {
            return P{{"bad JSON", req(A, "POST", anim() + "/pick", bad_json), 400, "not valid JSON"},
                     {"vertex not an integer", req(A, "POST", anim() + "/pick", json{{"frame", 0}, {"vertex", "0"}}), 400, "'vertex'"},
                     {"vertex out of range", req(A, "POST", anim() + "/pick", json{{"frame", 0}, {"vertex", 100000000}}), 400, "'vertex'"},
                     {"zero ray", req(A, "POST", anim() + "/pick", json{{"frame", 0}, {"ray", {{"origin", {0, 0, 5}}, {"direction", {0, 0, 0}}}}}),
                      400, "ray.direction"}};
        };
        rc.not_found = also(rc.not_found, [=, &w] {
            return P{{"frame out of range", req(A, "POST", anim() + "/pick", json{{"frame", 30}, {"vertex", 0}}), 404, "out of range"}};
        });
        m["POST /api/v1/animations/{id}/pick"] = rc;
    }

    // ---- clips
    m["POST /api/v1/clips"] = {
        [=, &w] { return P{{"copy", req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {w.alice_anim.feature}}}), 201}}; },
        [=, &w] {
            return P{{"bad JSON", req(A, "POST", "/api/v1/clips", bad_json), 400, "not valid JSON"},
                     {"features not an array", req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", "all"}}), 400, "'features'"},
                     {"no features", req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", json::array()}}), 400, "'features'"},
                     {"negative feature", req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {-1}}}), 400, "features[]"},
                     {"bad mode", req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {w.alice_anim.feature}}, {"mode", "move"}}),
                      400, "'mode'"}};
        },
        [=, &w] { return unauthorized(req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {w.alice_anim.feature}}})); },
        [=, &w] {
            return P{{"bob copies from alice's animation",
                      req(B, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {w.alice_anim.feature}}}), 403, "another user"},
                     {"bob cuts from alice's animation",
                      req(B, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {w.alice_anim.feature}}, {"mode", "cut"}}), 403,
                      "another user"}};
        },
        [=, &w] {
            return P{{"unknown animation", req(A, "POST", "/api/v1/clips", json{{"animation", "anope"}, {"features", {1}}}), 404, "no animation 'anope'"},
                     {"unknown feature", req(A, "POST", "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {2147483647}}}), 404,
                      "no feature 2147483647"}};
        }};
    m["POST /api/v1/clips/import"] = {
        [=, &w] { return P{{"import a feature file", req(A, "POST", "/api/v1/clips/import", w.clip_file, "application/octet-stream"), 201}}; },
        [=, &w] {
            std::string corrupt = w.clip_file;
            corrupt[corrupt.size() / 2] ^= 0x5a;
            return P{{"empty body", req(A, "POST", "/api/v1/clips/import", "", "application/octet-stream"), 400, "empty"},
                     {"not a feature file", req(A, "POST", "/api/v1/clips/import", "hello", "application/octet-stream"), 400, "upload"},
                     {"corrupt feature file", req(A, "POST", "/api/v1/clips/import", corrupt, "application/octet-stream"), 400, "upload"}};
        },
        [=, &w] { return unauthorized(req(A, "POST", "/api/v1/clips/import", w.clip_file, "application/octet-stream")); }, no_owner, no_id};
    {
        RouteCases rc = on_clip("");
        rc.success = [=, &w] { return P{{"clip", req(A, "GET", clip()), 200}}; };
        m["GET /api/v1/clips/{id}"] = rc;
    }
    {
        RouteCases rc;
        rc.success = [=, &w] {
            const std::string id = post(w.client(A), "/api/v1/clips/import", w.clip_file, "application/octet-stream").body.value("id", "");
            return P{{"delete a throwaway clip", req(A, "DELETE", "/api/v1/clips/" + id), 204}};
        };
        rc.bad_request = no_input;
        rc.unauthorized = [=, &w] { return unauthorized(req(A, "DELETE", clip())); };
        rc.forbidden = [=, &w] { return P{{"bob deletes alice's clip", req(B, "DELETE", clip()), 403, "another user"}}; };
        rc.not_found = [=] { return P{{"unknown clip", req(A, "DELETE", "/api/v1/clips/cnope"), 404, "no clip 'cnope'"}}; };
        m["DELETE /api/v1/clips/{id}"] = rc;
    }
    {
        RouteCases rc = on_clip("/file");
        rc.success = [=, &w] { return P{{"file", req(A, "GET", clip() + "/file"), 200}}; };
        m["GET /api/v1/clips/{id}/file"] = rc;
    }
    for (const std::string which : {"displacement", "normal"}) {
        RouteCases rc = on_clip("/stamps/0/" + which + ".exr", true);
        const auto stamped = [&w] { return "/api/v1/clips/" + w.stamp_clip_id(); };
        rc.success = [=] { return P{{"stamp 0", req(A, "GET", stamped() + "/stamps/0/" + which + ".exr"), 200}}; };
        rc.bad_request = [=] {
            return P{{"stamp not a number", req(A, "GET", stamped() + "/stamps/x/" + which + ".exr"), 400, "stamp index 'x'"},
                     {"negative stamp", req(A, "GET", stamped() + "/stamps/-1/" + which + ".exr"), 400, "stamp index '-1'"}};
        };
        const auto base_not_found = std::get<1>(rc.not_found);
        rc.not_found = [=] {
            P p = base_not_found();
            p.push_back({"stamp beyond the last", req(A, "GET", stamped() + "/stamps/999/" + which + ".exr"), 404, "no stamp 999"});
            return p;
        };
        m["GET /api/v1/clips/{id}/stamps/{k}/" + which + ".exr"] = rc;
    }
    {
        RouteCases rc = on_clip("/thumbnail.png");
        rc.success = [=, &w] { return P{{"thumbnail", req(A, "GET", clip() + "/thumbnail.png"), 200}}; };
        m["GET /api/v1/clips/{id}/thumbnail.png"] = rc;
    }

    // ---- pastes and history
    {
        RouteCases rc = on_animation("POST", "/pastes", paste_body());
        rc.success = [=, &w] { return P{{"paste", req(A, "POST", anim() + "/pastes", paste_body()), 201}}; };
        rc.bad_request = [=, &w] {
            const std::string c = w.clip_id();
            return P{{"bad JSON", req(A, "POST", anim() + "/pastes", bad_json), 400, "not valid JSON"},
                     {"no clip", req(A, "POST", anim() + "/pastes", json{{"position", {0, 0, 0}}}), 400, "'clip'"},
                     {"clip not a string", req(A, "POST", anim() + "/pastes", json{{"clip", 5}}), 400, "'clip'"},
                     {"zero scale", req(A, "POST", anim() + "/pastes", json{{"clip", c}, {"scale", {0, 1, 1}}}), 400, "scale"},
                     {"negative time scale", req(A, "POST", anim() + "/pastes", json{{"clip", c}, {"time_scale", -1}}), 400, "time scale"},
                     {"short position", req(A, "POST", anim() + "/pastes", json{{"clip", c}, {"position", {1, 2}}}), 400, "position"},
                     {"zero rotation", req(A, "POST", anim() + "/pastes", json{{"clip", c}, {"rotation", {0, 0, 0, 0}}}), 400, "rotation"}};
        };
        rc.forbidden = [=, &w] {
            return P{{"bob pastes on alice's animation", req(B, "POST", anim() + "/pastes", paste_body()), 403, "another user"},
                     {"bob pastes alice's clip on his own animation",
                      req(B, "POST", "/api/v1/animations/" + w.bob_anim + "/pastes", paste_body()), 403, "another user"}};
        };
        rc.not_found = [=, &w] {
            return P{{"unknown animation", req(A, "POST", "/api/v1/animations/anope/pastes", paste_body()), 404, "no animation 'anope'"},
                     {"unknown clip", req(A, "POST", anim() + "/pastes", json{{"clip", "cnope"}}), 404, "no clip 'cnope'"}};
        };
        m["POST /api/v1/animations/{id}/pastes"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/pastes", json());
        rc.success = [=, &w] { return P{{"pastes", req(A, "GET", anim() + "/pastes"), 200}}; };
        m["GET /api/v1/animations/{id}/pastes"] = rc;
    }
    {
        const json fade = {{"fade_in", 1}};
        RouteCases rc;
        rc.success = [=, &w] { return P{{"patch", req(A, "PATCH", anim() + "/pastes/" + w.paste, fade), 200}}; };
        rc.bad_request = [=, &w] {
            const std::string p = anim() + "/pastes/" + w.paste;
            return P{{"bad JSON", req(A, "PATCH", p, bad_json), 400, "not valid JSON"},
                     {"negative fade", req(A, "PATCH", p, json{{"fade_in", -1}}), 400, "fade"},
                     {"scale not a number", req(A, "PATCH", p, json{{"scale", "big"}}), 400, "scale"},
                     {"unknown field", req(A, "PATCH", p, json{{"colour", 1}}), 400, "colour"}};
        };
        rc.unauthorized = [=, &w] { return unauthorized(req(A, "PATCH", anim() + "/pastes/" + w.paste, fade)); };
        rc.forbidden = [=, &w] {
            return P{{"bob patches alice's paste", req(B, "PATCH", anim() + "/pastes/" + w.paste, fade), 403, "another user"}};
        };
        rc.not_found = [=, &w] {
            return P{{"unknown animation", req(A, "PATCH", "/api/v1/animations/anope/pastes/" + w.paste, fade), 404, "no animation 'anope'"},
                     {"unknown paste", req(A, "PATCH", anim() + "/pastes/pnope", fade), 404, "no paste 'pnope'"},
                     {"unknown clip to swap in", req(A, "PATCH", anim() + "/pastes/" + w.paste, json{{"clip", "cnope"}}), 404, "no clip 'cnope'"}};
        };
        m["PATCH /api/v1/animations/{id}/pastes/{pid}"] = rc;
    }
    {
        RouteCases rc;
        rc.success = [=, &w] {
            const std::string pid = post(w.client(A), anim() + "/pastes", paste_body()).body.value("id", "");
            return P{{"delete a throwaway paste", req(A, "DELETE", anim() + "/pastes/" + pid), 200}};
        };
        rc.bad_request = no_input;
        rc.unauthorized = [=, &w] { return unauthorized(req(A, "DELETE", anim() + "/pastes/" + w.paste)); };
        rc.forbidden = [=, &w] { return P{{"bob deletes alice's paste", req(B, "DELETE", anim() + "/pastes/" + w.paste), 403, "another user"}}; };
        rc.not_found = [=, &w] {
            return P{{"unknown animation", req(A, "DELETE", "/api/v1/animations/anope/pastes/" + w.paste), 404, "no animation 'anope'"},
                     {"unknown paste", req(A, "DELETE", anim() + "/pastes/pnope"), 404, "no paste 'pnope'"}};
        };
        m["DELETE /api/v1/animations/{id}/pastes/{pid}"] = rc;
    }
    {
        RouteCases rc = on_animation("POST", "/undo", json());
        rc.success = [=, &w] {
            post(w.client(A), anim() + "/pastes", paste_body());
            return P{{"undo a throwaway paste", req(A, "POST", anim() + "/undo"), 200}};
        };
        m["POST /api/v1/animations/{id}/undo"] = rc;
    }
    {
        RouteCases rc = on_animation("POST", "/redo", json());
        rc.success = [=, &w] {
            post(w.client(A), anim() + "/pastes", paste_body());
            post(w.client(A), anim() + "/undo", std::string());
            return P{{"redo", req(A, "POST", anim() + "/redo"), 200}};
        };
        m["POST /api/v1/animations/{id}/redo"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/history", json());
        rc.success = [=, &w] { return P{{"history", req(A, "GET", anim() + "/history"), 200}}; };
        m["GET /api/v1/animations/{id}/history"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/project", json());
        rc.success = [=, &w] { return P{{"project", req(A, "GET", anim() + "/project"), 200}}; };
        m["GET /api/v1/animations/{id}/project"] = rc;
    }
    {
        RouteCases rc = on_animation("GET", "/events", json(), true);
        rc.success = [=, &w] { return P{{"first event", stream(A, anim() + "/events"), 200, "", [](const Reply& r) {
                                        EXPECT_NE(r.raw.find("event: hello"), std::string::npos) << r.raw;
                                    }}}; };
        m["GET /api/v1/animations/{id}/events"] = rc;
    }

    // ---- export and jobs
    {
        const json ply = {{"format", "ply"}, {"frames", {0, 0}}};
        RouteCases rc = on_animation("POST", "/export", ply);
        rc.success = [=, &w] { return P{{"export", req(A, "POST", anim() + "/export", ply), 202, "", [&w](const Reply& r) { wait_for_job(w, r); }}}; };
        rc.bad_request = [=, &w] {
            return P{{"bad JSON", req(A, "POST", anim() + "/export", bad_json), 400, "not valid JSON"},
                     {"no format", req(A, "POST", anim() + "/export", json::object()), 400, "'format'"},
                     {"format without a writer", req(A, "POST", anim() + "/export", json{{"format", "stl"}}), 400, "stl"},
                     {"range out of frames", req(A, "POST", anim() + "/export", json{{"format", "ply"}, {"frames", {0, 30}}}), 400, "frames[1]"},
                     {"reversed range", req(A, "POST", anim() + "/export", json{{"format", "ply"}, {"frames", {5, 2}}}), 400, "first"},
                     {"edited not a boolean", req(A, "POST", anim() + "/export", json{{"format", "ply"}, {"edited", "yes"}}), 400, "'edited'"}};
        };
        m["POST /api/v1/animations/{id}/export"] = rc;
    }
    {
        RouteCases rc = on_job("GET", "");
        rc.success = [=, &w] { return P{{"job", req(A, "GET", job()), 200}}; };
        m["GET /api/v1/jobs/{job}"] = rc;
    }
    {
        RouteCases rc = on_job("DELETE", "");
        rc.success = [=, &w] {
            const Reply ex = post(w.client(A), anim() + "/export", json{{"format", "ply"}, {"frames", {0, 0}}});
            const std::string id = ex.body.value("job", "");
            return P{{"cancel a throwaway job", req(A, "DELETE", "/api/v1/jobs/" + id), 202, "",
                      [&w, id](const Reply&) { wait_job(w.client(Who::alice), id); }}};
        };
        m["DELETE /api/v1/jobs/{job}"] = rc;
    }
    {
        RouteCases rc = on_job("GET", "/events", true);
        rc.success = [=, &w] { return P{{"end event of a finished job", stream(A, job() + "/events"), 200, "", [](const Reply& r) {
                                        EXPECT_NE(r.raw.find("event: end"), std::string::npos) << r.raw;
                                    }}}; };
        m["GET /api/v1/jobs/{job}/events"] = rc;
    }
    {
        RouteCases rc = on_job("GET", "/result");
        rc.success = [=, &w] { return P{{"export zip", req(A, "GET", job() + "/result"), 200}}; };
        m["GET /api/v1/jobs/{job}/result"] = rc;
    }

    // ---- library
    m["POST /api/v1/library"] = {
        [=, &w] { return P{{"save", req(A, "POST", "/api/v1/library", json{{"clip", w.clip_id()}, {"name", "one more"}}), 201}}; },
        [=, &w] {
            const std::string c = w.clip_id();
            return P{{"bad JSON", req(A, "POST", "/api/v1/library", bad_json), 400, "not valid JSON"},
                     {"bad visibility", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"visibility", "public"}}), 400, "'visibility'"},
                     {"tags not an array", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"tags", "splash"}}), 400, "'tags'"},
                     {"tag not a string", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"tags", {1}}}), 400, "tags[]"},
                     {"empty name", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"name", ""}}), 400, "name"},
                     {"name too long", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"name", std::string(201, 'n')}}), 400, "name"},
                     {"empty tag", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"tags", {""}}}), 400, "tag"},
                     {"control character in the name", req(A, "POST", "/api/v1/library", json{{"clip", c}, {"name", "a\nb"}}), 400, "control"}};
        },
        [=, &w] { return unauthorized(req(A, "POST", "/api/v1/library", json{{"clip", w.clip_id()}})); },
        [=, &w] { return P{{"bob saves alice's clip", req(B, "POST", "/api/v1/library", json{{"clip", w.clip_id()}}), 403, "another user"}}; },
        [=, &w] { return P{{"unknown clip", req(A, "POST", "/api/v1/library", json{{"clip", "cnope"}}), 404, "no clip 'cnope'"}}; }};
    m["GET /api/v1/library"] = {
        [=, &w] { return P{{"list", req(B, "GET", "/api/v1/library"), 200, "", [&w](const Reply& r) {
                            // Bob sees alice's shared item and not her private one.
                            std::set<std::string> ids;
                            for (const json& i : r.body) ids.insert(i["id"].get<std::string>());
                            EXPECT_TRUE(ids.count(w.shared_item)) << r.raw;
                            EXPECT_FALSE(ids.count(w.private_item)) << r.raw;
                        }}}; },
        [=, &w] {
            return P{{"query too long", req(A, "GET", "/api/v1/library?q=" + std::string(300, 'q')), 400, "'q'"},
                     {"tag too long", req(A, "GET", "/api/v1/library?tag=" + std::string(100, 't')), 400, "'tag'"},
                     {"control character in the query", req(A, "GET", "/api/v1/library?q=a%01b"), 400, "'q'"},
                     {"query not UTF-8", req(A, "GET", "/api/v1/library?q=%FF"), 400, "UTF-8"}};
        },
        [=, &w] { return unauthorized(req(A, "GET", "/api/v1/library")); },
        NotApplicable{"lists the caller's own and shared items (checked by its success probe)"}, no_id};
    {
        RouteCases rc = on_item("GET", "");
        rc.success = [=, &w] { return P{{"bob reads alice's shared item", req(B, "GET", "/api/v1/library/" + w.shared_item), 200}}; };
        m["GET /api/v1/library/{id}"] = rc;
    }
    {
        RouteCases rc = on_item("PATCH", "", "owner");
        rc.success = [=, &w] { return P{{"retag", req(A, "PATCH", item(), json{{"tags", {"splash", "private"}}}), 200}}; };
        rc.bad_request = [=, &w] {
            return P{{"bad JSON", req(A, "PATCH", item(), bad_json), 400, "not valid JSON"},
                     {"nothing to change", req(A, "PATCH", item(), json::object()), 400, "nothing to change"},
                     {"unknown field", req(A, "PATCH", item(), json{{"owner", "bob"}}), 400, "'owner'"},
                     {"bad visibility", req(A, "PATCH", item(), json{{"visibility", "public"}}), 400, "'visibility'"},
                     {"tags not an array", req(A, "PATCH", item(), json{{"tags", "splash"}}), 400, "'tags'"},
                     {"empty tag beside a good name", req(A, "PATCH", item(), json{{"name", "renamed"}, {"tags", {""}}}), 400, "tag"},
                     {"empty name", req(A, "PATCH", item(), json{{"name", ""}}), 400, "name"}};
        };
        // With a good body, so that what is refused is the item, not the request.
        const json rename{{"name", "mine"}};
        rc.forbidden = [=, &w] {
            return P{{"bob on alice's private item", req(B, "PATCH", item(), rename), 403, "owner"},
                     {"bob renames alice's shared item", req(B, "PATCH", "/api/v1/library/" + w.shared_item, rename), 403, "owner"}};
        };
        rc.not_found = [=] {
            return P{{"unknown item", req(A, "PATCH", "/api/v1/library/lnope", rename), 404, "no library item 'lnope'"},
                     {"id not UTF-8", req(A, "PATCH", "/api/v1/library/%FF", rename), 404, "no library item"}};
        };
        m["PATCH /api/v1/library/{id}"] = rc;
    }
    {
        RouteCases rc = on_item("DELETE", "", "owner");
        rc.success = [=, &w] {
            const std::string id = post(w.client(A), "/api/v1/library", json{{"clip", w.clip_id()}, {"name", "throwaway"}}).body.value("id", "");
            return P{{"delete a throwaway item", req(A, "DELETE", "/api/v1/library/" + id), 204}};
        };
        const auto base_forbidden = std::get<1>(rc.forbidden);
        rc.forbidden = [=, &w] {
            P p = base_forbidden();
            p.push_back({"bob deletes alice's shared item", req(B, "DELETE", "/api/v1/library/" + w.shared_item), 403, "owner"});
            return p;
        };
        m["DELETE /api/v1/library/{id}"] = rc;
    }
    {
        RouteCases rc = on_item("GET", "/thumbnail.png");
        rc.success = [=, &w] { return P{{"thumbnail", req(A, "GET", item() + "/thumbnail.png"), 200}}; };
        m["GET /api/v1/library/{id}/thumbnail.png"] = rc;
    }
    {
        RouteCases rc = on_item("POST", "/clip");
        rc.success = [=, &w] { return P{{"take as clip", req(B, "POST", "/api/v1/library/" + w.shared_item + "/clip"), 201}}; };
        m["POST /api/v1/library/{id}/clip"] = rc;
    }
    return m;
}

const char* const column_names[] = {"success", "400", "401", "403", "404"};

void run_probe(World& w, const std::string& route, const Probe& p)
{
    const bool refused = p.status >= 400;
    const json before = refused ? snapshot(w) : json();
    const Reply r = send(w, p.request);
    const std::string context = route + " [" + p.label + "] " + p.request.method + " " + p.request.path;
    if (refused) {
        expect_problem(r, p.status, context);
        const std::string detail = r.body.is_object() ? r.body.value("detail", "") : "";
        EXPECT_NE(detail.find(p.detail), std::string::npos) << context << ": detail '" << detail << "' does not name '" << p.detail << "'";
        EXPECT_EQ(snapshot(w), before) << context << ": a refused request changed the server's state";
    } else {
        EXPECT_TRUE(r.status == p.status || (p.or_status != 0 && r.status == p.or_status)) << context << ": " << r.raw.substr(0, 400);
    }
    if (p.then) p.then(r);
}

} // namespace

// The same matrix against both library backends: SQLite in the state dir and PostgreSQL.
class ServerErrorMatrix : public ::testing::TestWithParam<std::string> {
protected:
    static void TearDownTestSuite() { PgCluster::instance().stop(); }
};

INSTANTIATE_TEST_SUITE_P(Library, ServerErrorMatrix, ::testing::Values("sqlite", "postgres"),
                         [](const ::testing::TestParamInfo<std::string>& param_info) { return param_info.param; });

TEST_P(ServerErrorMatrix, EveryRouteAnswersItsSuccessAndEachApplicableError)
{
    std::string library_uri;
    if (GetParam() == "postgres") {
        const std::string& why = PgCluster::instance().failure();
        ASSERT_TRUE(why.empty()) << "cannot start the PostgreSQL test cluster: " << why;
        library_uri = PgCluster::instance().new_database();
    }
    // The matrix sends dozens of 401 probes from one address: the failed-authentication rate
    // limit (tested in server_security_test) is off here, or it would answer them 429.
    TestServer s("matrix_" + GetParam(), 8, {}, [&](server::ServerConfig& c) {
        c.library_uri = library_uri;
        c.auth_failure_limit = 0;
    });
    World w(s);
    w.clients[Who::admin] = s.client();
    w.clients[Who::anonymous] = s.client("");
    w.clients[Who::wrong_token] = s.client("not-a-valid-token");
    for (const char* name : {"alice", "bob"}) {
        const Reply u = post(w.client(Who::admin), "/api/v1/users", json{{"name", name}});
        ASSERT_EQ(u.status, 201) << u.raw;
        w.clients[std::string(name) == "alice" ? Who::alice : Who::bob] = s.client(u.body["token"]);
    }
    auto& alice = w.client(Who::alice);
    w.alice_anim = load_and_detect(alice);
    const Reply bob_plane = post(w.client(Who::bob), "/api/v1/animations",
                                 json{{"procedural", {{"kind", "plane"}, {"resolution", 4}, {"frames", 2}}}});
    ASSERT_EQ(bob_plane.status, 202) << bob_plane.raw;
    wait_job(w.client(Who::bob), bob_plane.body["job"]);
    w.bob_anim = bob_plane.body["id"];
    const Reply clip = post(alice, "/api/v1/clips", json{{"animation", w.alice_anim.id}, {"features", {w.alice_anim.feature}}});
    ASSERT_EQ(clip.status, 201) << clip.raw;
    w.clip = clip.body;
    // The longest splash-flip-32 feature (a static corner of the tank) folds in projection, so
    // every one of its frames is copied as a stitched mesh and it has no stamp: the stamp routes use
    // the committed v1.0 clip, whose frames are stamps, uploaded by alice.
    std::ifstream vector_file(fs::path(STSCULPT_TEST_DATA) / "clips" / "v1_0_small.stsclip", std::ios::binary);
    const std::string vector_bytes((std::istreambuf_iterator<char>(vector_file)), std::istreambuf_iterator<char>());
    const Reply stamp_clip = post(alice, "/api/v1/clips/import", vector_bytes, "application/octet-stream");
    ASSERT_EQ(stamp_clip.status, 201) << stamp_clip.raw;
    w.stamp_clip = stamp_clip.body;
    ASSERT_GE(w.stamp_clip["representations"]["differential"].get<int>(), 1) << "the stamp routes need a differential frame";
    w.clip_file = get(alice, "/api/v1/clips/" + w.clip_id() + "/file").raw;
    const Reply paste = post(alice, w.anim() + "/pastes", json{{"clip", w.clip_id()}});
    ASSERT_EQ(paste.status, 201) << paste.raw;
    w.paste = paste.body["id"];
    const Reply ex = post(alice, w.anim() + "/export", json{{"format", "obj"}, {"frames", {0, 1}}});
    ASSERT_EQ(ex.status, 202) << ex.raw;
    w.job = ex.body["job"];
    ASSERT_EQ(wait_job(alice, w.job)["state"], "done");
    w.private_item = post(alice, "/api/v1/library", json{{"clip", w.clip_id()}, {"name", "private splash"}}).body.value("id", "");
    w.shared_item = post(alice, "/api/v1/library", json{{"clip", w.clip_id()}, {"name", "shared splash"}, {"visibility", "shared"}})
                        .body.value("id", "");
    ASSERT_FALSE(w.private_item.empty() || w.shared_item.empty());

    const std::map<std::string, RouteCases> matrix = error_matrix(w);
    std::set<std::string> table;
    for (const server::RouteInfo& route : server::route_table()) table.insert(route.method + " " + route.path);
    for (const std::string& route : table) EXPECT_TRUE(matrix.count(route)) << "route " << route << " has no entry in the error matrix";
    for (const auto& [route, cases] : matrix) EXPECT_TRUE(table.count(route)) << "matrix entry " << route << " is not a route";

    // The matrix as a table on stderr (the report quotes it): probes per status, '-' not applicable.
    std::cerr << "route | success | 400 | 401 | 403 | 404\n";
    for (const server::RouteInfo& route : server::route_table()) {
        const std::string key = route.method + " " + route.path;
        const auto it = matrix.find(key);
        if (it == matrix.end()) continue;
        const RouteCases& rc = it->second;
        std::string row = key;
        int index = 0;
        for (const Column* column : {&rc.success, &rc.bad_request, &rc.unauthorized, &rc.forbidden, &rc.not_found}) {
            const char* name = column_names[index++];
            if (const auto* na = std::get_if<NotApplicable>(column)) {
                EXPECT_FALSE(na->why.empty()) << key << " " << name;
                EXPECT_NE(column, &rc.success) << key << ": every route has a success probe";
                row += " | -";
                continue;
            }
            const std::vector<Probe> probes = std::get<1>(*column)();
            EXPECT_FALSE(probes.empty()) << key << " " << name;
            for (const Probe& p : probes) {
                if (column != &rc.success) {
                    EXPECT_EQ(std::to_string(p.status), std::string(name)) << key << " [" << p.label << "]";
                }
                run_probe(w, key, p);
            }
            row += " | " + std::to_string(probes.size());
        }
        std::cerr << row << "\n";
    }
}
