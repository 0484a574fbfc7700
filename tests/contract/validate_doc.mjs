#!/usr/bin/env node
// validate_doc.mjs FILE_OR_URL: checks an OpenAPI 3.0.3 document with two off-the-shelf
// validators and its examples against their schemas. Exits 1 with the messages when
// any check fails, 0 when all pass.
//
//   1. @apidevtools/swagger-parser validate(): the official 3.0 schema, $refs resolve,
//      path parameters declared, unique operationIds, ...
//   2. @seriousme/openapi-schema-validator: strict, against the official OpenAPI 3.0
//      JSON schema (every Schema Object keyword checked, no unknown fields).
//   3. Every example: a Schema Object's example (and default) against that schema, a
//      media type's or parameter's example and each of its examples' value against its
//      schema (with OpenAPI 3.0.3 semantics: oas.mjs).
//
// usage: node tests/contract/validate_doc.mjs build/release/openapi.json
//        node tests/contract/validate_doc.mjs http://127.0.0.1:8080/v1/openapi.json
import { readFile } from "node:fs/promises";
import { need, needEsm, compileDoc, eachSchema, schemaErrors, ptr, resolve } from "./oas.mjs";

async function load(src) {
  if (/^https?:\/\//.test(src)) {
    const r = await fetch(src);
    if (!r.ok) throw new Error(`GET ${src}: ${r.status}`);
    return await r.text();
  }
  return await readFile(src, "utf8");
}

async function main() {
  const src = process.argv[2];
  if (!src) {
    console.error("usage: validate_doc.mjs FILE_OR_URL");
    process.exit(2);
  }
  const text = await load(src);
  const doc = JSON.parse(text);
  const failures = [];
  const fail = (who, msgs) => failures.push([who, msgs]);

  // 1. swagger-parser (it dereferences in place: give it a copy).
  const SwaggerParser = need("@apidevtools/swagger-parser");
  try {
    await SwaggerParser.validate(JSON.parse(text));
  } catch (e) {
    // Its message has one line per error; the lines that only say that a Schema
    // Object failed the Schema-or-Reference oneOf because of an error named on another
    // line are left out.
    const lines = String(e.message || e).split("\n").map((l) => l.trim()).filter((l) => l &&
      !/ must have required property '\$ref'$/.test(l) && !/ must match exactly one schema in oneOf$/.test(l));
    fail("@apidevtools/swagger-parser validate()", lines.length ? lines : [String(e.message || e)]);
  }

  // 2. @seriousme/openapi-schema-validator, strict against the official 3.0 schema.
  const { Validator } = await needEsm("@seriousme/openapi-schema-validator");
  const v = new Validator({ allErrors: true });
  const res = await v.validate(JSON.parse(text));
  if (!res.valid) {
    const errs = Array.isArray(res.errors) ? res.errors : [res.errors];
    const all = errs.map((e) => typeof e === "string" ? e :
      `${e.instancePath || "(root)"} ${e.message || ""} ${e.params ? JSON.stringify(e.params) : ""} [${e.schemaPath || ""}]`);
    const specific = all.filter((l) => !/missingProperty":"\$ref"/.test(l) && !/ must match exactly one schema in oneOf/.test(l));
    fail("@seriousme/openapi-schema-validator (OpenAPI 3.0 JSON schema, strict)", specific.length ? specific : all);
  } else if (v.version !== "3.0") {
    fail("@seriousme/openapi-schema-validator", [`version ${v.version}, expected 3.0`]);
  }

  // 3. Examples against their schemas.
  let examples = 0;
  let c;
  try {
    c = await compileDoc(doc);
  } catch (e) {
    fail("schemas (openapi-schema-to-json-schema + ajv-draft-04)", [String(e.stack || e)]);
  }
  if (c) {
    const check = (where, parts, value) => {
      examples++;
      let errs;
      try {
        errs = schemaErrors(c, parts, value);
      } catch (e) {
        fail(`example ${where}`, [`schema ${ptr(parts)} does not compile: ${e.message}`]);
        return;
      }
      if (errs.length) fail(`example ${where} against ${ptr(parts)}`, errs);
    };
    for (const [parts, s] of c.schemas) {
      eachSchema(parts, s, (p, sub) => {
        if (sub.$ref) return;
        // The example (and the default, which 3.0.3 also wants to conform) of a Schema
        // Object inside another is checked against it through its own pointer.
        if ("example" in sub) check(ptr([...p, "example"]), p, sub.example);
        if ("default" in sub) check(ptr([...p, "default"]), p, sub.default);
      });
    }
    for (const [parts, h] of c.holders) {
      if (!h.schema) continue;
      const sp = [...parts, "schema"];
      if ("example" in h) check(ptr([...parts, "example"]), sp, h.example);
      for (const [name, ex] of Object.entries(h.examples || {})) {
        const e = resolve(doc, ex);
        if (e && "value" in e) check(ptr([...parts, "examples", name]), sp, e.value);
        else if (e && !e.externalValue) fail(`example ${ptr([...parts, "examples", name])}`, ["no value"]);
      }
    }
  }

  if (failures.length) {
    for (const [who, msgs] of failures) {
      console.error(`FAIL ${who}:`);
      for (const m of msgs.slice(0, 200)) console.error("  " + m);
      if (msgs.length > 200) console.error(`  ... and ${msgs.length - 200} more`);
    }
    console.error(`${src}: ${failures.length} check(s) failed`);
    process.exit(1);
  }
  console.log(`${src}: valid OpenAPI ${doc.openapi} (swagger-parser, ` +
    `@seriousme/openapi-schema-validator); ${examples} example(s) and default(s) match their schemas`);
}

main().catch((e) => {
  console.error(/^tests\/contract:/.test(e.message || "") ? e.message : String(e.stack || e));
  process.exit(1);
});
