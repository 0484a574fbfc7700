#!/usr/bin/env node
// response_validator.mjs: checks HTTP responses against an OpenAPI 3.0.3 document.
//
// A long-running process (tests/integration/harness.py starts one per Python process).
// It reads one JSON object per line on stdin and answers one JSON line on stdout:
//
//   in:  {"doc_key": K, "doc": {...}}          load (and compile) a document under key K
//        {"doc_url": U}                        or fetch it (kept under key U)
//        {"doc_key": K | "doc_url": U, "method": "GET", "path": "/v1/jobs?limit=2",
//         "status": 200, "content_type": "application/json", "body": "..."}
//   out: {"ok": true, "operation": "GET /v1/jobs -> 200 application/json"}
//        {"ok": false, "errors": ["..."], "operation": "..."}
//
// The checks: the path matches a path of the document (literal paths before templates),
// the method is an operation of it, the status is one of its responses (exact, then
// 1XX..5XX, then default), the content type is one of that response's media types
// (type/subtype equal, the declared parameters present), or the response declares no
// content and the body is empty; a JSON media type's body must parse and validate
// against its schema (OpenAPI 3.0.3 semantics: oas.mjs). text/event-stream, text/plain
// and other non-JSON bodies: status and content type only.
//
// Requests that no operation describes are checked against the document's
// x-undeclared-requests: {"unknown-path": {status: Response}, "unknown-method": ...,
// "options": ...}; HEAD is checked as GET without its body.
import readline from "node:readline";
import { compileDoc, schemaErrors, pointerParts, resolve } from "./oas.mjs";

const docs = new Map();

async function loadDoc(msg) {
  const key = msg.doc_key || msg.doc_url;
  if (!key) throw new Error("no doc_key or doc_url");
  if (msg.doc) {
    docs.set(key, await compileDoc(typeof msg.doc === "string" ? JSON.parse(msg.doc) : msg.doc));
  } else if (!docs.has(key)) {
    if (!msg.doc_url) throw new Error(`document ${key} was not loaded`);
    const r = await fetch(msg.doc_url);
    if (!r.ok) throw new Error(`GET ${msg.doc_url}: ${r.status}`);
    docs.set(key, await compileDoc(await r.json()));
  }
  return docs.get(key);
}

// The path item of the document for a request path: [template, item] or null.
function matchPath(doc, urlPath) {
  const paths = doc.paths || {};
  if (paths[urlPath]) return [urlPath, paths[urlPath]];
  const segs = urlPath.split("/");
  let best = null, bestLiteral = -1;
  for (const [tpl, item] of Object.entries(paths)) {
    const ts = tpl.split("/");
    if (ts.length !== segs.length) continue;
    let literal = 0, ok = true;
    for (let i = 0; i < ts.length && ok; i++) {
      if (/^\{[^}]+\}$/.test(ts[i])) ok = segs[i] !== "";
      else if (ts[i] === segs[i]) literal++;
      else ok = false;
    }
    if (ok && literal > bestLiteral) { best = [tpl, item]; bestLiteral = literal; }
  }
  return best;
}

function parseMediaType(s) {
  const [essence, ...params] = String(s || "").split(";");
  const p = {};
  for (const q of params) {
    const i = q.indexOf("=");
    if (i > 0) p[q.slice(0, i).trim().toLowerCase()] = q.slice(i + 1).trim().replace(/^"|"$/g, "").toLowerCase();
  }
  return { essence: essence.trim().toLowerCase(), params: p };
}

function mediaMatches(declared, sent) {
  const d = parseMediaType(declared), s = parseMediaType(sent);
  const [dt, ds] = d.essence.split("/"), [st, ss] = s.essence.split("/");
  if (dt !== "*" && dt !== st) return 0;
  if (ds !== "*" && ds !== ss) return 0;
  for (const [k, v] of Object.entries(d.params)) if (s.params[k] !== v) return 0;
  return 1 + (dt !== "*") + (ds !== "*") + Object.keys(d.params).length;
}

const isJson = (mt) => /^application\/([a-z0-9.+-]*\+)?json$/.test(parseMediaType(mt).essence);

// The response declared for status among responses: [key, response, pointer parts of
// the (resolved) response] or null.
function pickResponse(c, responses, parts, status) {
  const keys = [String(status), `${String(status)[0]}XX`, "default"];
  for (const k of keys) {
    if (!responses || !(k in responses)) continue;
    let r = responses[k], rp = [...parts, k];
    let guard = 0;
    while (r && r.$ref && guard++ < 10) { rp = pointerParts(r.$ref); r = resolve(c.doc, { $ref: r.$ref }); }
    return [k, r, rp];
  }
  return null;
}

function check(c, msg) {
  const errors = [];
  const method = String(msg.method || "GET").toLowerCase();
  const urlPath = String(msg.path || "/").split("?")[0].split("#")[0];
  const status = Number(msg.status);
  const doc = c.doc;
  const und = doc["x-undeclared-requests"] || {};
  const m = matchPath(doc, urlPath);
  let responses, parts, opName;
  const lookup = method === "head" ? "get" : method;
  if (m && m[1][lookup]) {
    responses = m[1][lookup].responses;
    parts = ["paths", m[0], lookup, "responses"];
    opName = `${method.toUpperCase()} ${m[0]}`;
  } else {
    const which = method === "options" ? "options" : m ? "unknown-method" : "unknown-path";
    responses = und[which];
    parts = ["x-undeclared-requests", which];
    opName = `${method.toUpperCase()} ${urlPath} (${which}: x-undeclared-requests)`;
    if (!responses) {
      errors.push(`${opName}: the document declares no operation for this request ` +
        `and no x-undeclared-requests.${which}`);
      return { ok: false, errors, operation: opName };
    }
  }
  const got = pickResponse(c, responses, parts, status);
  if (!got) {
    errors.push(`${opName}: status ${status} is not declared (declared: ${Object.keys(responses || {}).join(", ")})`);
    return { ok: false, errors, operation: opName };
  }
  const [key, resp, rparts] = got;
  const ctype = msg.content_type || "";
  const body = msg.body == null ? "" : String(msg.body);
  const content = (resp && resp.content) || {};
  const declared = Object.keys(content);
  opName += ` -> ${status}` + (key !== String(status) ? ` (as ${key})` : "");
  if (declared.length === 0) {
    if (body.length > 0 && method !== "head")
      errors.push(`${opName}: the response declares no content, but a body of ${body.length} bytes (${ctype || "no content type"}) came`);
    return { ok: errors.length === 0, errors, operation: opName };
  }
  if (!ctype) {
    if (body.length === 0 && status === 204) return { ok: true, errors, operation: opName };
    errors.push(`${opName}: no Content-Type; declared: ${declared.join(", ")}`);
    return { ok: false, errors, operation: opName };
  }
  let best = null, bestScore = 0;
  for (const mt of declared) {
    const sc = mediaMatches(mt, ctype);
    if (sc > bestScore) { best = mt; bestScore = sc; }
  }
  if (!best) {
    errors.push(`${opName}: content type ${JSON.stringify(ctype)} is not declared (declared: ${declared.join(", ")})`);
    return { ok: false, errors, operation: opName };
  }
  opName += ` ${best}`;
  if (method === "head" || !isJson(best) || !content[best].schema) return { ok: true, errors, operation: opName };
  let value;
  try {
    value = JSON.parse(body);
  } catch (e) {
    errors.push(`${opName}: the body is not JSON (${e.message}): ${JSON.stringify(body.slice(0, 200))}`);
    return { ok: false, errors, operation: opName };
  }
  const sp = [...rparts, "content", best, "schema"];
  for (const e of schemaErrors(c, sp, value)) errors.push(`${opName}: body ${e}`);
  const out = { ok: errors.length === 0, errors, operation: opName };
  if (value && typeof value === "object" && typeof value.kind === "string" && /\/result$/.test(urlPath))
    out.kind = value.kind;
  return out;
}

const rl = readline.createInterface({ input: process.stdin, crlfDelay: Infinity });
let chain = Promise.resolve();
rl.on("line", (line) => {
  chain = chain.then(async () => {
    let out;
    try {
      const msg = JSON.parse(line);
      const c = await loadDoc(msg);
      out = msg.method ? check(c, msg) : { ok: true, loaded: msg.doc_key || msg.doc_url };
    } catch (e) {
      out = { ok: false, errors: ["response_validator: " + String(e.stack || e)] };
    }
    process.stdout.write(JSON.stringify(out) + "\n");
  });
});
rl.on("close", () => { chain.then(() => process.exit(0)); });
