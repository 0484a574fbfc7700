// oas.mjs: what validate_doc.mjs and response_validator.mjs share.
//
// The node modules are the ones pinned in tests/browser/package-lock.json, installed into
// tests/browser/node_modules by tests/node_modules.sh (npm ci). Schemas are checked with
// OpenAPI 3.0.3 semantics: each Schema Object is turned into JSON Schema draft 04 by
// @openapi-contrib/openapi-schema-to-json-schema (nullable: true adds "null" to the
// type, and only when the same Schema Object has a type, as 3.0.3 says; example,
// readOnly, ... dropped) and compiled by ajv-draft-04 (exclusiveMinimum/Maximum are
// booleans there, as in 3.0.3) with the formats of ajv-formats.
import { createRequire } from "node:module";
import { existsSync } from "node:fs";
import { fileURLToPath, pathToFileURL } from "node:url";
import path from "node:path";

const here = path.dirname(fileURLToPath(import.meta.url));
export const ROOT = path.resolve(here, "../..");
export const MODULES = path.join(ROOT, "tests/browser/node_modules");
export const INSTALL = "bash tests/node_modules.sh";

const require = createRequire(path.join(ROOT, "tests/browser/package.json"));

export function need(name) {
  if (!existsSync(path.join(MODULES, name, "package.json"))) {
    throw new Error(`tests/contract: the node module ${name} is not installed in ` +
      `tests/browser/node_modules; run '${INSTALL}' (npm ci of tests/browser/package-lock.json)`);
  }
  return require(name);
}

export async function needEsm(name) {
  need(name);
  return import(pathToFileURL(require.resolve(name)).href);
}

// JSON pointer helpers.
export const esc = (s) => String(s).replace(/~/g, "~0").replace(/\//g, "~1");
export const ptr = (parts) => parts.length ? "/" + parts.map(esc).join("/") : "";

// Every Schema Object position of an OpenAPI 3.0 document that is not inside another
// schema (those are reached by the converter's own recursion): components.schemas.*,
// and the schema of each parameter, header and media type. Returns [[pointer parts,
// schema object]]. Each media type / parameter also yields its examples through
// visitExamples.
export function topSchemas(doc) {
  const out = [];
  const mediaAndParams = [];
  const add = (parts, s) => { if (s && typeof s === "object") out.push([parts, s]); };
  const comps = doc.components || {};
  for (const [k, s] of Object.entries(comps.schemas || {})) add(["components", "schemas", k], s);
  const visitHolder = (parts, h) => {            // a parameter, header or media type
    if (!h || typeof h !== "object" || h.$ref) return;
    if (h.schema) add([...parts, "schema"], h.schema);
    mediaAndParams.push([parts, h]);
    for (const [mt, m] of Object.entries(h.content || {})) visitHolder([...parts, "content", mt], m);
  };
  const visitResponse = (parts, r) => {
    if (!r || typeof r !== "object" || r.$ref) return;
    for (const [h, v] of Object.entries(r.headers || {})) visitHolder([...parts, "headers", h], v);
    for (const [mt, m] of Object.entries(r.content || {})) visitHolder([...parts, "content", mt], m);
  };
  const visitOperation = (parts, op) => {
    (op.parameters || []).forEach((p, i) => visitHolder([...parts, "parameters", String(i)], p));
    const rb = op.requestBody;
    if (rb && !rb.$ref)
      for (const [mt, m] of Object.entries(rb.content || {}))
        visitHolder([...parts, "requestBody", "content", mt], m);
    for (const [st, r] of Object.entries(op.responses || {})) visitResponse([...parts, "responses", st], r);
  };
  for (const [p, item] of Object.entries(doc.paths || {})) {
    (item.parameters || []).forEach((q, i) => visitHolder(["paths", p, "parameters", String(i)], q));
    for (const m of METHODS) if (item[m]) visitOperation(["paths", p, m], item[m]);
  }
  for (const [k, p] of Object.entries(comps.parameters || {})) visitHolder(["components", "parameters", k], p);
  for (const [k, h] of Object.entries(comps.headers || {})) visitHolder(["components", "headers", k], h);
  for (const [k, r] of Object.entries(comps.responses || {})) visitResponse(["components", "responses", k], r);
  for (const [k, rb] of Object.entries(comps.requestBodies || {}))
    for (const [mt, m] of Object.entries((rb && rb.content) || {}))
      visitHolder(["components", "requestBodies", k, "content", mt], m);
  return { schemas: out, holders: mediaAndParams };
}

export const METHODS = ["get", "put", "post", "delete", "options", "head", "patch", "trace"];

// Every Schema Object inside schema s (s included), with its pointer parts.
export function eachSchema(parts, s, fn) {
  if (!s || typeof s !== "object" || Array.isArray(s)) return;
  fn(parts, s);
  if (s.$ref) return;
  for (const k of ["allOf", "anyOf", "oneOf"])
    if (Array.isArray(s[k])) s[k].forEach((x, i) => eachSchema([...parts, k, String(i)], x, fn));
  for (const k of ["not", "items"]) if (s[k]) eachSchema([...parts, k], s[k], fn);
  if (s.additionalProperties && typeof s.additionalProperties === "object")
    eachSchema([...parts, "additionalProperties"], s.additionalProperties, fn);
  for (const [k, v] of Object.entries(s.properties || {})) eachSchema([...parts, "properties", k], v, fn);
}

export function get(doc, parts) {
  let o = doc;
  for (const p of parts) o = o == null ? undefined : o[p];
  return o;
}

function set(doc, parts, v) {
  let o = doc;
  for (const p of parts.slice(0, -1)) o = o[p];
  o[parts[parts.length - 1]] = v;
}

// A compiled document: ajv validators of any schema position by JSON pointer.
export async function compileDoc(doc) {
  const Ajv = need("ajv-draft-04");
  const addFormats = need("ajv-formats");
  const { fromSchema } = need("@openapi-contrib/openapi-schema-to-json-schema");
  const conv = JSON.parse(JSON.stringify(doc));
  const { schemas, holders } = topSchemas(doc);
  for (const [parts, s] of schemas) {
    const j = fromSchema(s, { cloneSchema: true, strictMode: true });
    delete j.$schema;
    set(conv, parts, j);
  }
  const ajv = new (Ajv.default || Ajv)({ allErrors: true, strict: false, validateFormats: true });
  (addFormats.default || addFormats)(ajv);
  const ID = "urn:gimbal:openapi";
  // Only the schema positions are handed to ajv (not the rest of the document).
  const container = { id: ID };
  for (const [parts] of schemas) {
    let o = container;
    for (const p of parts.slice(0, -1)) o = o[p] = o[p] || {};
    o[parts[parts.length - 1]] = get(conv, parts);
  }
  ajv.addSchema(container, ID);
  const cache = new Map();
  const validatorAt = (parts) => {
    const key = ptr(parts);
    if (!cache.has(key)) cache.set(key, ajv.compile({ $ref: ID + "#" + key }));
    return cache.get(key);
  };
  return { doc, ajv, schemas, holders, validatorAt };
}

export function ajvMessages(errors, limit = 20) {
  return (errors || []).slice(0, limit).map((e) => {
    let extra = "";
    if (e.keyword === "additionalProperties") extra = ` (${e.params.additionalProperty})`;
    else if (e.keyword === "enum") extra = ` (${JSON.stringify(e.params.allowedValues)})`;
    return `${e.instancePath || "(root)"} ${e.message}${extra} [schema ${e.schemaPath}]`;
  });
}

export function pointerParts(pointer) {
  if (pointer === "" || pointer === "#") return [];
  return pointer.replace(/^#/, "").split("/").slice(1).map((s) => s.replace(/~1/g, "/").replace(/~0/g, "~"));
}

export function resolve(doc, o) {
  let guard = 0;
  while (o && typeof o === "object" && typeof o.$ref === "string" && guard++ < 20) {
    if (!o.$ref.startsWith("#")) throw new Error("external $ref " + o.$ref);
    o = get(doc, pointerParts(o.$ref));
  }
  return o;
}

// Errors of value against the schema at parts; when the schema is a oneOf whose branches
// each fix "kind" (the result kinds), the errors of the branch of the body's kind.
export function schemaErrors(c, parts, value) {
  const validate = c.validatorAt(parts);
  if (validate(value)) return [];
  const schema = resolve(c.doc, get(c.doc, parts));
  if (schema && Array.isArray(schema.oneOf) && value && typeof value === "object" && "kind" in value) {
    for (const br of schema.oneOf) {
      const target = br.$ref ? resolve(c.doc, br) : br;
      const kinds = target && target.properties && target.properties.kind && target.properties.kind.enum;
      if (br.$ref && Array.isArray(kinds) && kinds.includes(value.kind)) {
        const v2 = c.validatorAt(pointerParts(br.$ref));
        if (v2(value)) return ajvMessages(validate.errors);   // the branch holds: another clause failed
        return [`(as ${br.$ref}, kind ${value.kind})`, ...ajvMessages(v2.errors, 25)];
      }
    }
  }
  return ajvMessages(validate.errors, 25);
}
