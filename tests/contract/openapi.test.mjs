// Contract checks of proto/openapi.yaml (run with `node --test`, or ./run.sh):
//  (a) it is a valid OpenAPI 3 document (@seriousme/openapi-schema-validator);
//  (b) every operation has responses, every $ref resolves, and the document keeps the API's
//      conventions (path parameters declared, errors as problem+json, auth on all but /health);
//  (c) its (method, path) pairs equal those `stsculpt-server --print-routes` prints
//      (binary: $STSCULPT_SERVER_BIN, default ../../build/bin/stsculpt-server from this file).
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { existsSync, readFileSync } from "node:fs";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";

import { Validator } from "@seriousme/openapi-schema-validator";
import { parse } from "yaml";

import { schemaValidators } from "./schemas.mjs";

const here = dirname(fileURLToPath(import.meta.url));
const specPath = resolve(here, "../../proto/openapi.yaml");
const serverBin = process.env.STSCULPT_SERVER_BIN
  ? resolve(process.env.STSCULPT_SERVER_BIN)
  : resolve(here, "../../build/bin/stsculpt-server");

const METHODS = ["get", "put", "post", "delete", "options", "head", "patch", "trace"];

const spec = parse(readFileSync(specPath, "utf8"));

function* operations(doc) {
  for (const [path, item] of Object.entries(doc.paths ?? {}))
    for (const method of METHODS) if (item[method]) yield { path, method, item, op: item[method] };
}

// Resolves a local JSON pointer ("#/components/schemas/Vec3") in the document.
function resolvePointer(doc, ref) {
  if (!ref.startsWith("#/")) return { ok: false, why: "not a local reference (external $refs are not allowed)" };
  let node = doc;
  for (const raw of ref.slice(2).split("/")) {
    const key = decodeURIComponent(raw).replaceAll("~1", "/").replaceAll("~0", "~");
    if (node === null || typeof node !== "object" || !(key in node)) return { ok: false, why: `no '${key}'` };
    node = node[key];
  }
  return { ok: true, node };
}

function deref(doc, node) {
  const seen = new Set();
  while (node && typeof node === "object" && typeof node.$ref === "string") {
    if (seen.has(node.$ref)) throw new Error(`$ref cycle at ${node.$ref}`);
    seen.add(node.$ref);
    node = resolvePointer(doc, node.$ref).node;
  }
  return node;
}

// Every $ref in the document with where it sits; example values are data, not references.
function collectRefs(node, where, out) {
  if (Array.isArray(node)) node.forEach((v, i) => collectRefs(v, `${where}/${i}`, out));
  else if (node && typeof node === "object")
    for (const [k, v] of Object.entries(node)) {
      if (k === "$ref" && typeof v === "string") out.push({ where, ref: v });
      else if (k !== "example" && k !== "examples") collectRefs(v, `${where}/${k}`, out);
    }
  return out;
}

function pathParameterNames(doc, item, op) {
  const names = new Set();
  for (const p of [...(item.parameters ?? []), ...(op.parameters ?? [])]) {
    const param = deref(doc, p);
    if (param?.in === "path") names.add(param.name);
  }
  return names;
}

test("(a) proto/openapi.yaml is a valid OpenAPI 3 document", async () => {
  const validator = new Validator();
  const result = await validator.validate(spec);
  assert.ok(result.valid, `not a valid OpenAPI document:\n${JSON.stringify(result.errors, null, 2)}`);
  assert.match(String(validator.version), /^3\./, `expected OpenAPI 3.x, the validator read ${validator.version}`);
});

test("(b) every operation has responses, a unique operationId and its path parameters", () => {
  const problems = [];
  const ids = new Map();
  for (const { path, method, item, op } of operations(spec)) {
    const where = `${method.toUpperCase()} ${path}`;
    if (!op.responses || Object.keys(op.responses).length === 0) problems.push(`${where}: no responses`);
    if (!op.operationId) problems.push(`${where}: no operationId`);
    else if (ids.has(op.operationId)) problems.push(`${where}: operationId ${op.operationId} also used by ${ids.get(op.operationId)}`);
    else ids.set(op.operationId, where);
    const templated = new Set([...path.matchAll(/\{([^}]+)\}/g)].map((m) => m[1]));
    const declared = pathParameterNames(spec, item, op);
    for (const n of templated) if (!declared.has(n)) problems.push(`${where}: path parameter {${n}} not declared`);
    for (const n of declared) if (!templated.has(n)) problems.push(`${where}: declares path parameter '${n}' missing from the path`);
  }
  assert.ok(ids.size > 0, "the document has no operations");
  assert.deepEqual(problems, []);
});

test("(b) every $ref resolves", () => {
  const refs = collectRefs(spec, "", []);
  assert.ok(refs.length > 0, "expected $refs in the document");
  const broken = [];
  for (const { where, ref } of refs) {
    const r = resolvePointer(spec, ref);
    if (!r.ok) broken.push(`${where}: ${ref} (${r.why})`);
  }
  assert.deepEqual(broken, []);
});

test("(b) every 4xx/5xx response is application/problem+json with the Problem schema", () => {
  const problem = spec.components?.schemas?.Problem;
  assert.ok(problem, "components.schemas.Problem is missing");
  for (const f of ["type", "title", "status", "detail"]) {
    assert.ok(problem.properties?.[f], `Problem has no property '${f}'`);
    assert.ok(problem.required?.includes(f), `Problem does not require '${f}'`);
  }
  const wrong = [];
  for (const { path, method, op } of operations(spec))
    for (const [status, response] of Object.entries(op.responses ?? {})) {
      if (!/^[45]/.test(status)) continue;
      const r = deref(spec, response);
      const schema = r?.content?.["application/problem+json"]?.schema;
      if (schema?.$ref !== "#/components/schemas/Problem")
        wrong.push(`${method.toUpperCase()} ${path} ${status}: not application/problem+json with $ref Problem`);
    }
  assert.deepEqual(wrong, []);
});

test("(b) bearer auth (or ?token=) on every operation but GET /api/v1/health", () => {
  const schemes = spec.components?.securitySchemes ?? {};
  assert.equal(schemes.bearerAuth?.type, "http");
  assert.equal(schemes.bearerAuth?.scheme, "bearer");
  assert.equal(schemes.tokenQuery?.in, "query");
  assert.equal(schemes.tokenQuery?.name, "token");
  const global = spec.security ?? [];
  assert.ok(global.some((s) => "bearerAuth" in s), "top-level security does not name bearerAuth");
  const wrong = [];
  for (const { path, method, op } of operations(spec)) {
    const security = op.security ?? global;
    const isHealth = method === "get" && path === "/api/v1/health";
    if (isHealth && security.length !== 0) wrong.push(`GET ${path}: must need no authentication (security: [])`);
    if (!isHealth && !security.some((s) => "bearerAuth" in s)) wrong.push(`${method.toUpperCase()} ${path}: no bearerAuth`);
    if (!isHealth && !op.responses?.["401"]) wrong.push(`${method.toUpperCase()} ${path}: no 401 response`);
  }
  assert.deepEqual(wrong, []);
});

test("(c) the routes of openapi.yaml equal `stsculpt-server --print-routes`", () => {
  assert.ok(
    existsSync(serverBin),
    `server binary not found: ${serverBin}\n` +
      "Build it first (cmake --build build --target stsculpt-server), or set STSCULPT_SERVER_BIN to its path.",
  );
  let out;
  try {
    out = execFileSync(serverBin, ["--print-routes"], { encoding: "utf8", timeout: 30000, stdio: ["ignore", "pipe", "pipe"] });
  } catch (e) {
    assert.fail(
      `${serverBin} --print-routes failed (exit ${e.status ?? e.signal ?? e.code}):\n${e.stderr ?? ""}${e.stdout ?? ""}`,
    );
  }
  const served = new Set();
  const malformed = [];
  for (const line of out.split(/\r?\n/)) {
    const l = line.trim();
    if (!l) continue;
    const m = /^([A-Z]+)\s+(\/\S*)$/.exec(l);
    if (!m) malformed.push(l);
    else served.add(`${m[1]} ${m[2]}`);
  }
  assert.deepEqual(malformed, [], "lines of --print-routes that are not 'METHOD PATH'");
  assert.ok(served.size > 0, `${serverBin} --print-routes printed no route`);

  const documented = new Set([...operations(spec)].map(({ method, path }) => `${method.toUpperCase()} ${path}`));
  const notServed = [...documented].filter((r) => !served.has(r)).sort();
  const notDocumented = [...served].filter((r) => !documented.has(r)).sort();
  assert.deepEqual(
    { inOpenapiButNotServed: notServed, servedButNotInOpenapi: notDocumented },
    { inOpenapiButNotServed: [], servedButNotInOpenapi: [] },
    "proto/openapi.yaml and the server's route table differ",
  );
});

// ---- (d) lint: what a linter (redocly's recommended rules) reports, checked here offline.

const SCHEMA_CHILDREN = ["items", "not", "additionalProperties"];
const SCHEMA_LISTS = ["allOf", "anyOf", "oneOf"];

/** Calls visit(schema, where) on `schema` and every schema nested in it. */
function walkSchema(schema, where, visit) {
  if (!schema || typeof schema !== "object" || Array.isArray(schema)) return;
  visit(schema, where);
  for (const [name, child] of Object.entries(schema.properties ?? {})) walkSchema(child, `${where}/properties/${name}`, visit);
  for (const k of SCHEMA_CHILDREN) if (typeof schema[k] === "object") walkSchema(schema[k], `${where}/${k}`, visit);
  for (const k of SCHEMA_LISTS) (schema[k] ?? []).forEach((child, i) => walkSchema(child, `${where}/${k}/${i}`, visit));
}

/** Every schema of the document, with its examples: components, parameters, bodies, headers. */
function* schemasWithExamples(doc) {
  for (const [name, schema] of Object.entries(doc.components?.schemas ?? {})) yield { schema, where: `#/components/schemas/${name}`, examples: [] };
  const mediaTypes = (content, where) =>
    Object.entries(content ?? {}).map(([type, m]) => ({
      schema: m.schema,
      where: `${where}/content/${type}`,
      examples: [...("example" in m ? [m.example] : []), ...Object.values(m.examples ?? {}).map((e) => e.value)],
    }));
  const holders = [];
  for (const { path, method, item, op } of operations(doc)) {
    const where = `${method.toUpperCase()} ${path}`;
    for (const p of [...(item.parameters ?? []), ...(op.parameters ?? [])]) if (!p.$ref) holders.push({ schema: p.schema, where: `${where} parameter ${p.name}`, examples: "example" in p ? [p.example] : [] });
    if (op.requestBody) holders.push(...mediaTypes(op.requestBody.content, `${where} request`));
    for (const [status, r] of Object.entries(op.responses ?? {})) {
      if (r.$ref) continue;
      holders.push(...mediaTypes(r.content, `${where} ${status}`));
      for (const [h, header] of Object.entries(r.headers ?? {})) holders.push({ schema: header.schema, where: `${where} ${status} header ${h}`, examples: "example" in header ? [header.example] : [] });
    }
  }
  for (const [name, r] of Object.entries(doc.components?.responses ?? {})) holders.push(...mediaTypes(r.content, `#/components/responses/${name}`));
  for (const [name, p] of Object.entries(doc.components?.parameters ?? {})) holders.push({ schema: p.schema, where: `#/components/parameters/${name}`, examples: "example" in p ? [p.example] : [] });
  yield* holders.filter((h) => h.schema);
}

test("(d) lint: nullable only beside a type, tags described, no licence without a URL", () => {
  const wrong = [];
  for (const { schema, where } of schemasWithExamples(spec))
    walkSchema(schema, where, (s, at) => {
      if (s.nullable === true && !("type" in s)) wrong.push(`${at}: nullable without type`);
    });
  const declared = new Map((spec.tags ?? []).map((t) => [t.name, t]));
  for (const t of declared.values()) if (!t.description) wrong.push(`tag '${t.name}' has no description`);
  for (const { path, method, op } of operations(spec))
    for (const t of op.tags ?? []) if (!declared.has(t)) wrong.push(`${method.toUpperCase()} ${path}: tag '${t}' is not declared`);
  if (spec.info?.license && !spec.info.license.url) wrong.push("info.license has no url");
  assert.deepEqual(wrong, []);
});

test("(d) lint: every example is valid against its schema", () => {
  const schemas = schemaValidators(spec);
  const invalid = [];
  let checked = 0;
  for (const { schema, where, examples } of schemasWithExamples(spec)) {
    const all = [...examples.map((e) => ({ at: where, schema, value: e }))];
    walkSchema(schema, where, (s, at) => {
      if ("example" in s) all.push({ at: `${at}/example`, schema: s, value: s.example });
    });
    for (const { at, schema: s, value } of all) {
      if (s.type === "string" && s.format === "binary") continue;
      const validate = schemas.compile(s);
      ++checked;
      if (!validate(value)) invalid.push(`${at}: ${schemas.errorsText(validate)}`);
    }
  }
  assert.ok(checked > 20, `only ${checked} examples found`);
  assert.deepEqual(invalid, []);
});
