// tests/http/openapi_validate.mjs: the independent validators of tests/http/test_openapi.py.
// node openapi_validate.mjs DIR: DIR/openapi.json must be a valid OpenAPI 3.1 document
// (@seriousme/openapi-schema-validator, the OAS 3.1 JSON Schema), and each DIR/case-*.json,
// {"schema": "<components.schemas name>", "value": ...}, must validate against that schema of
// the document (Ajv 2020-12, the document's own $refs). Prints one line per check
// ("ok - ..." / "not ok - ..."); exits 1 on any failure. npm packages from package.json
// (installed by `make node_modules/@seriousme/openapi-schema-validator/package.json`).
import { readFileSync, readdirSync } from "node:fs";
import { join } from "node:path";
import { Validator } from "@seriousme/openapi-schema-validator";
import Ajv2020 from "ajv/dist/2020.js";

const dir = process.argv[2];
const doc = JSON.parse(readFileSync(join(dir, "openapi.json"), "utf8"));
let failed = 0;
const report = (ok, name, detail) => {
  console.log(`${ok ? "ok" : "not ok"} - ${name}${ok || !detail ? "" : ": " + detail}`);
  if (!ok) failed++;
};

const validator = new Validator();
const res = await validator.validate(structuredClone(doc));
report(res.valid && validator.version === "3.1",
  `openapi.json is a valid OpenAPI ${validator.version} document (@seriousme/openapi-schema-validator)`,
  String(JSON.stringify(res.errors ?? "")).slice(0, 800));

// x-dimension, x-unit: annotations of the params schemas, allowed by OAS 3.1 ("x-" keys)
const ajv = new Ajv2020({ strict: false, allErrors: true });
ajv.addSchema({ $id: "doc", components: doc.components });
for (const f of readdirSync(dir).filter((n) => n.startsWith("case-")).sort()) {
  const c = JSON.parse(readFileSync(join(dir, f), "utf8"));
  let ok = false, detail = "";
  try {
    const v = ajv.getSchema(`doc#/components/schemas/${c.schema.replace(/~/g, "~0").replace(/\//g, "~1")}`);
    ok = v ? v(c.value) : false;
    detail = v ? ajv.errorsText(v.errors).slice(0, 600) : "no such schema";
  } catch (e) {
    detail = String(e).slice(0, 600);
  }
  report(ok, `${c.label}: validates against components.schemas.${c.schema}`, detail);
}
process.exit(failed ? 1 : 0);
