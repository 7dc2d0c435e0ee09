// The server answers as proto/openapi.yaml says, on a full workflow against a real server (the
// bundled demo animation): load, detect, paint, pick, name a feature, copy, import, paste, edit,
// undo, redo, export, the library, and the errors a client meets on the way. Every response's
// status must be documented for its operation, its body must match the documented schema of its
// media type (ajv over the document's schemas, OpenAPI 3.0 `nullable` included), and documented
// required headers must be there. Request bodies the test sends are checked against the document
// too: a body the server refuses as unknown or malformed must be one the document refuses.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";

import { parse } from "yaml";

import { scratch, startServer } from "../e2e/server.mjs";
import { schemaValidators } from "./schemas.mjs";

const here = dirname(fileURLToPath(import.meta.url));
const spec = parse(readFileSync(resolve(here, "../../proto/openapi.yaml"), "utf8"));
const METHODS = ["get", "put", "post", "delete", "patch"];

// ---- the document as validators

const schemas = schemaValidators(spec);

const compiled = new Map();
function validatorFor(where, schema) {
  if (!compiled.has(where)) compiled.set(where, schemas.compile(schema));
  return compiled.get(where);
}

function deref(node) {
  while (node && node.$ref) node = node.$ref.slice(2).split("/").reduce((n, k) => n[k.replaceAll("~1", "/")], spec);
  return node;
}

const routes = [];
for (const [template, item] of Object.entries(spec.paths))
  for (const method of METHODS)
    if (item[method]) {
      const names = [...template.matchAll(/\{([^}]+)\}/g)].length;
      const pattern = new RegExp(`^${template.replace(/\{[^}]+\}/g, "[^/]+")}$`);
      routes.push({ method: method.toUpperCase(), template, pattern, names, op: item[method] });
    }
// A literal segment wins over a parameter (`/clips/import` is not `/clips/{id}`).
routes.sort((a, b) => a.names - b.names);

function operationOf(method, pathname) {
  return routes.find((r) => r.method === method && r.pattern.test(pathname));
}

// ---- what the workflow saw

const seen = []; // { where, status }
const problems = [];

function mediaType(headers) {
  return (headers.get("content-type") ?? "").split(";")[0].trim();
}

/** Checks one exchange against the document; records what is wrong in `problems`. */
function check(method, pathname, res, text) {
  const route = operationOf(method, pathname);
  const where = `${method} ${pathname} -> ${res.status}`;
  if (!route) return problems.push(`${where}: no operation in openapi.yaml`);
  seen.push({ operation: `${method} ${route.template}`, status: res.status });
  const documented = route.op.responses[String(res.status)] ?? route.op.responses.default;
  if (!documented) return problems.push(`${where}: status not documented for ${method} ${route.template} (has ${Object.keys(route.op.responses)})`);
  const response = deref(documented);
  for (const [name, header] of Object.entries(response.headers ?? {}))
    if (deref(header).required && res.headers.get(name) === null) problems.push(`${where}: required header ${name} missing`);
  const type = mediaType(res.headers);
  const content = response.content ?? {};
  if (Object.keys(content).length === 0) {
    if (text.length > 0) problems.push(`${where}: body (${type}) where the document has none`);
    return;
  }
  if (!(type in content)) return problems.push(`${where}: media type '${type}' not documented (has ${Object.keys(content)})`);
  const schema = content[type].schema;
  if (!schema || !/json$/.test(type)) return;
  let body;
  try {
    body = JSON.parse(text);
  } catch {
    return problems.push(`${where}: ${type} body is not JSON: ${text.slice(0, 80)}`);
  }
  const validate = validatorFor(`${method} ${route.template} ${res.status} ${type}`, schema);
  if (!validate(body))
    problems.push(`${where}: body does not match the schema: ${schemas.errorsText(validate)}; body ${JSON.stringify(body).slice(0, 300)}`);
}

/** Records a status other than `status` as a problem (so one run lists every disagreement). */
function expect(res, status, why = "") {
  if (res.status !== status) problems.push(`expected ${status}, got ${res.status}${why ? ` (${why})` : ""}: ${String(JSON.stringify(res.body)).slice(0, 200)}`);
  return res;
}

/** Checks a request body against the operation's documented request schema; true when valid. */
function requestValid(method, pathname, body) {
  const route = operationOf(method, pathname);
  const schema = route?.op.requestBody?.content?.["application/json"]?.schema;
  assert.ok(schema, `${method} ${pathname}: no JSON request schema documented`);
  return validatorFor(`${method} ${route.template} request`, schema)(body);
}

let server, work;

/** One request, checked; resolves to {status, body (parsed when JSON), headers, bytes}. */
async function call(method, route, { body, raw, headers = {}, auth = true } = {}) {
  const h = { ...headers };
  if (auth) h.Authorization = `Bearer ${server.token}`;
  if (body !== undefined) h["Content-Type"] = "application/json";
  if (raw !== undefined) h["Content-Type"] ??= "application/octet-stream";
  const res = await fetch(`${server.url}/api/v1${route}`, { method, headers: h, body: raw ?? (body !== undefined ? JSON.stringify(body) : undefined) });
  const bytes = Buffer.from(await res.arrayBuffer());
  const text = /json|text|obj/.test(mediaType(res.headers)) ? bytes.toString("utf8") : bytes.length ? "<binary>" : "";
  check(method, `/api/v1${route.split("?")[0]}`, res, text);
  let parsed = text;
  try { parsed = JSON.parse(text); } catch { /* not JSON */ }
  return { status: res.status, body: parsed, headers: res.headers, bytes };
}

async function until(what, fn, ms = 120000) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) assert.fail(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

before(async () => {
  work = scratch();
  server = await startServer(work);
});

after(async () => {
  await server?.stop();
  work?.remove();
});

test("a full workflow answers as openapi.yaml documents it", { timeout: 600000 }, async () => {
  expect(await call("GET", "/health", { auth: false }), 200);
  expect(await call("GET", "/me", { auth: false }), 401);
  expect(await call("GET", "/me"), 200);
  expect(await call("GET", "/me", { auth: false, headers: { Authorization: `bearer ${server.token}` } }), 200, "the scheme is case-insensitive");
  expect(await call("POST", "/users", { body: { name: "carol" } }), 201);
  expect(await call("POST", "/users", { body: { name: "carol" } }), 409, "a name that is taken");

  // The demo animation, loaded at start; then a second one from the data root, and a plane.
  const demo = await until("the demo animation", async () => {
    const list = await call("GET", "/animations");
    return list.body.find((a) => a.state === "ready");
  });
  const id = demo.id;
  const loaded = await call("POST", "/animations", { body: { name: "again", source: "splash-flip-32" } });
  assert.equal(loaded.status, 202);
  expect(await call("GET", `/jobs/${loaded.body.job}`), 200);
  const plane = await call("POST", "/animations", { body: { name: "plane", procedural: { kind: "plane", size: 2, resolution: 33, frames: 30 } } });
  assert.equal(plane.status, 202);
  await until("the plane", async () => (await call("GET", `/animations/${plane.body.id}`)).body.state === "ready");
  expect(await call("GET", `/animations/${id}`), 200);
  expect(await call("GET", "/animations/nope"), 404);

  // Frames: Draco with and without attributes, PLY, OBJ, a 304, out of range.
  const bare = await call("GET", `/animations/${id}/frames/3`);
  assert.equal(bare.status, 200);
  if (bare.headers.get("x-attributes") !== "") problems.push("X-Attributes must be there and empty when no attribute was asked for");
  const etag = bare.headers.get("etag");
  expect(await call("GET", `/animations/${id}/frames/3`, { headers: { "If-None-Match": etag } }), 304);
  expect(await call("GET", `/animations/${id}/frames/3?format=ply`), 200);
  expect(await call("GET", `/animations/${id}/frames/3?format=obj`), 200);
  expect(await call("GET", `/animations/${id}/frames/999`), 404, "a frame out of range");
  expect(await call("GET", `/animations/${id}/frames/x`), 400, "a frame that is not a number");

  // Detection: state before and after, a refused body, features, paint, pick, a name.
  const fresh = await call("GET", `/animations/${plane.body.id}/detection`);
  assert.equal(fresh.body.detected, false);
  assert.equal(fresh.body.color_range, null);
  const none = expect(await call("GET", `/animations/${plane.body.id}/features`), 200, "features before any detection");
  assert.deepEqual(none.body, [], "no feature before any detection");
  for (const bad of [{ gamma: 25, colour: 1 }, { lambda: 0 }, { aggregation: { method: "nearest" } }]) {
    expect(await call("PUT", `/animations/${id}/detection`, { body: bad }), 400, JSON.stringify(bad));
    if (requestValid("PUT", `/api/v1/animations/${id}/detection`, bad)) problems.push(`the document accepts the detection ${JSON.stringify(bad)} the server refuses`);
  }
  const params = { beta: 10, gamma: 25, lambda: 1, threshold: "signed", morphology: [{ op: "close", order: 4 }] };
  if (!requestValid("PUT", `/api/v1/animations/${id}/detection`, params)) problems.push(`the document refuses the detection ${JSON.stringify(params)}`);
  const detected = await call("PUT", `/animations/${id}/detection`, { body: params });
  assert.ok(detected.status === 200 || detected.status === 202, `detection: ${detected.status}`);
  if (detected.status === 202) await until("detection", async () => (await call("GET", `/jobs/${detected.body.job}`)).body.state === "done");
  assert.equal((await call("GET", `/animations/${id}/detection`)).body.detected, true);
  // With a playhead: the answer and the job as documented (ready_frames), then the same
  // parameters again.
  const previewed = await call("PUT", `/animations/${id}/detection?playhead=17&window=3`, { body: { ...params, gamma: 30 } });
  assert.ok(previewed.status === 200 || previewed.status === 202, `detection with a playhead: ${previewed.status}`);
  if (previewed.status === 202) {
    await until("detection with a playhead", async () => (await call("GET", `/jobs/${previewed.body.job}`)).body.state === "done");
    assert.deepEqual((await call("GET", `/jobs/${previewed.body.job}`)).body.ready_frames, [16, 17, 18]);
  }
  expect(await call("PUT", `/animations/${id}/detection?playhead=100000`, { body: params }), 400, "a playhead past the end");
  const again = await call("PUT", `/animations/${id}/detection`, { body: params });
  if (again.status === 202) await until("detection", async () => (await call("GET", `/jobs/${again.body.job}`)).body.state === "done");
  const attributed = await call("GET", `/animations/${id}/frames/17?attributes=curvature,region,feature`);
  assert.match(attributed.headers.get("x-attributes"), /^curvature:1:levels\d+(\/[-+.0-9e]+=[-+.0-9e]+){2,},region:1:uint8,feature:1:int16$/);
  expect(await call("GET", `/animations/${id}/frames/17?attributes=colour`), 400);
  const features = (await call("GET", `/animations/${id}/features?include_boundary=1&include_noise=1`)).body;
  assert.ok(features.length > 0);
  const listed = (await call("GET", `/animations/${id}/features`)).body;
  const longest = listed.reduce((a, f) => (!a || f.end - f.start > a.end - a.start ? f : a), null);
  const painted = await call("POST", `/animations/${id}/paint`, { body: { frame: longest.start, vertices: [0, 1, 2], mode: "add" } });
  assert.equal(painted.status, 200);
  expect(await call("POST", `/animations/${id}/paint`, { body: { frame: 999, vertices: [0], mode: "add" } }), 404, "paint on a frame out of range");
  // A click straight down onto the centre of the feature's first frame hits the surface.
  const [cx, cy] = longest.frames[0].center;
  const pick = await call("POST", `/animations/${id}/pick`, { body: { frame: longest.start, ray: { origin: [cx, cy, 5], direction: [0, 0, -1] } } });
  assert.equal(pick.status, 200);
  assert.notEqual(pick.body.vertex, null, `the ray hits the surface: ${JSON.stringify(pick.body)}`);
  expect(await call("POST", `/animations/${id}/pick`, { body: { frame: 500, ray: { origin: [0, 0, 5], direction: [0, 0, -1] } } }), 404, "pick on a frame out of range");
  const refreshed = (await call("GET", `/animations/${id}/features`)).body;
  const target = refreshed.reduce((a, f) => (!a || f.end - f.start > a.end - a.start ? f : a), null);
  expect(await call("PATCH", `/animations/${id}/features/${target.id}`, { body: { name: "crown" } }), 200);
  expect(await call("PATCH", `/animations/${id}/features/99999`, { body: { name: "x" } }), 404);

  // Clips: copy, its file, import, stamps and thumbnail; then a paste and its edits.
  const clip = await call("POST", "/clips", { body: { animation: id, features: [target.id], mode: "copy" } });
  assert.equal(clip.status, 201);
  if (clip.headers.get("location") !== `/api/v1/clips/${clip.body.id}`) problems.push(`POST /clips: Location ${clip.headers.get("location")}`);
  const info = await call("GET", `/clips/${clip.body.id}`);
  assert.equal(info.status, 200);
  const file = await call("GET", `/clips/${clip.body.id}/file`);
  assert.equal(file.status, 200);
  expect(await call("POST", "/clips/import", { raw: file.bytes }), 201);
  expect(await call("POST", "/clips/import", { raw: Buffer.from("not a clip") }), 400);
  expect(await call("GET", `/clips/${clip.body.id}/thumbnail.png`), 200);
  const stamped = await call("POST", "/clips", { body: { animation: id, features: [target.id], mode: "copy", representation: "stamps" } });
  assert.equal(stamped.status, 201);
  expect(await call("GET", `/clips/${stamped.body.id}/stamps/0/displacement.exr`), 200);
  expect(await call("GET", `/clips/${stamped.body.id}/stamps/0/normal.exr`), 200);
  expect(await call("GET", `/clips/${stamped.body.id}/stamps/9999/normal.exr`), 404);

  const badPaste = { clip: clip.body.id, start_frame: 2, colour: "red" };
  expect(await call("POST", `/animations/${plane.body.id}/pastes`, { body: badPaste }), 400);
  if (requestValid("POST", `/api/v1/animations/${plane.body.id}/pastes`, badPaste)) problems.push("the document accepts a paste field the server refuses");
  const paste = await call("POST", `/animations/${plane.body.id}/pastes`, { body: { clip: clip.body.id, start_frame: 2, position: [0, 0, 0] } });
  assert.equal(paste.status, 201);
  expect(await call("GET", `/animations/${plane.body.id}/pastes`), 200);
  const pid = paste.body.id;
  expect(await call("PATCH", `/animations/${plane.body.id}/pastes/${pid}`, { body: { scale: [1.2, 1.2, 1.2], fade_in: 2 } }), 200);
  expect(await call("PATCH", `/animations/${plane.body.id}/pastes/${pid}`, { body: { sparkle: 1 } }), 400);
  expect(await call("GET", `/animations/${plane.body.id}/frames/4`), 200);
  expect(await call("POST", `/animations/${plane.body.id}/undo`), 200);
  expect(await call("POST", `/animations/${plane.body.id}/redo`), 200);
  expect(await call("POST", `/animations/${plane.body.id}/redo`), 409, "nothing to redo");
  expect(await call("GET", `/animations/${plane.body.id}/history`), 200);
  expect(await call("GET", `/animations/${plane.body.id}/project`), 200);
  expect(await call("DELETE", `/clips/${clip.body.id}`), 409, "a clip still pasted");

  // Export as a job, its result, and the job's deletion.
  const exported = await call("POST", `/animations/${plane.body.id}/export`, { body: { format: "obj", frames: [2, 4] } });
  assert.equal(exported.status, 202);
  await until("the export", async () => (await call("GET", `/jobs/${exported.body.job}`)).body.state === "done");
  expect(await call("GET", `/jobs/${exported.body.job}/result`), 200);
  expect(await call("DELETE", `/jobs/${exported.body.job}`), 202, "cancelling a finished job leaves it as it is");
  assert.equal((await call("GET", `/jobs/${exported.body.job}`)).body.state, "done");

  // The library: save, list, read, tag, thumbnail, back to a clip, delete.
  const item = await call("POST", "/library", { body: { clip: clip.body.id, name: "crown", tags: ["splash"] } });
  assert.equal(item.status, 201);
  expect(await call("GET", "/library"), 200);
  expect(await call("GET", `/library/${item.body.id}`), 200);
  expect(await call("PATCH", `/library/${item.body.id}`, { body: { tags: ["splash", "crown"] } }), 200);
  expect(await call("GET", `/library/${item.body.id}/thumbnail.png`), 200);
  expect(await call("POST", `/library/${item.body.id}/clip`), 201);
  expect(await call("DELETE", `/library/${item.body.id}`), 204);

  // Tear down: the paste, the clips, the animations.
  expect(await call("DELETE", `/animations/${plane.body.id}/pastes/${pid}`), 200);
  expect(await call("DELETE", `/clips/${stamped.body.id}`), 204);
  expect(await call("DELETE", `/animations/${loaded.body.id}`), 204);
  const outside = await call("POST", "/animations", { body: { name: "out", source: "../../etc" } });
  if (outside.status !== 400 && outside.status !== 403) problems.push(`a source outside the data root: ${outside.status}`);

  assert.deepEqual(problems, [], "responses that disagree with openapi.yaml");
  assert.ok(seen.length > 60, `the workflow made ${seen.length} checked requests`);
});

test("an event stream opens with the documented hello event", async () => {
  const res = await fetch(`${server.url}/api/v1/animations`, { headers: { Authorization: `Bearer ${server.token}` } });
  const id = (await res.json())[0].id;
  const controller = new AbortController();
  const stream = await fetch(`${server.url}/api/v1/animations/${id}/events?token=${server.token}`, { signal: controller.signal });
  assert.equal(stream.status, 200);
  assert.equal(mediaType(stream.headers), "text/event-stream");
  const reader = stream.body.getReader();
  let text = "";
  while (!/\n\n/.test(text)) text += new TextDecoder().decode((await reader.read()).value);
  controller.abort();
  const event = /^event: (\S+)/m.exec(text)?.[1];
  const documented = spec.paths["/api/v1/animations/{id}/events"].get.description;
  assert.ok(event, `the first event has a name: ${text}`);
  assert.match(documented, new RegExp(`\`event: ${event}\``), `openapi.yaml documents the '${event}' event the stream opens with`);
});
