// The schemas of proto/openapi.yaml as validators, shared by the contract tests: ajv in draft-04
// mode (the dialect OpenAPI 3.0 writes its schemas in, `nullable` included), the document's
// components registered once so that local references resolve.
import Ajv from "ajv-draft-04";
import addFormats from "ajv-formats";

/** A copy of `schema` whose local references point into the schema registered as "openapi". */
function anchored(schema) {
  if (Array.isArray(schema)) return schema.map(anchored);
  if (!schema || typeof schema !== "object") return schema;
  const out = {};
  for (const [k, v] of Object.entries(schema))
    out[k] = k === "$ref" && typeof v === "string" && v.startsWith("#/") ? `openapi${v}` : anchored(v);
  return out;
}

/**
 * Validators for the schemas of `spec`: compile(schema) gives a function that checks a value
 * against a schema of the document (inline or a component); errorsText(validate) says why not.
 */
export function schemaValidators(spec) {
  const ajv = new Ajv({ strict: false, allErrors: true });
  addFormats(ajv);
  ajv.addSchema({ components: spec.components }, "openapi");
  return {
    compile: (schema) => ajv.compile(anchored(schema)),
    errorsText: (validate) => ajv.errorsText(validate.errors),
  };
}
