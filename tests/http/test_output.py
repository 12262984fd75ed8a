"""tests/http/test_output.py: output hygiene (issue 19). A fuzz-style run of random binary
uploads and bodies (fixed seed) where every error answer must be strict UTF-8 JSON of the
error shape (before, a message cut inside a UTF-8 character, or quoting an upload's bytes,
was invalid JSON); sweep cells a spreadsheet would run as formulas neutralised in the batch
CSV summary (OWASP); key limits range-checked (422 with the path, never truncated:
rate_per_min 99999999999 was stored as 1215752191)."""
import json
import os
import random
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, axial, check, done, is_error  # noqa: E402

srv = Server(workers=1, config="key_rate_per_min = 0\n").start()
rng = random.Random(19)


def strict_error(data):
    """The parsed error body, or None when it is not strict UTF-8 JSON of the error shape."""
    try:
        body = json.loads(data.decode("utf-8", errors="strict"))
    except (UnicodeDecodeError, ValueError):
        return None
    return body if is_error(body) else None


def junk(n):
    """n bytes biased to what breaks text handling: UTF-8 lead and continuation bytes,
    controls, quotes, backslashes and CSV punctuation among random bytes."""
    pool = [0xC3, 0xE2, 0xF0, 0x80, 0xBF, 0xFF, 0x00, 0x0A, 0x0D, 0x09, 0x22, 0x5C, 0x2C]
    return bytes(rng.choice(pool) if rng.random() < 0.5 else rng.randrange(256) for _ in range(n))


def csv_like(n):
    """A CSV head whose column names hold junk, so an error message quotes them."""
    return b"time," + junk(rng.randrange(1, 200)) + b",x\n1,2,3\n" + junk(n)


bad, answers = [], 0
for i in range(60):
    kind = i % 6
    if kind == 0:
        st, hd, data = srv.request("POST", "/api/v1/uploads", body=junk(rng.randrange(1, 4000)),
                                   headers={"Content-Type": "text/csv"})
    elif kind == 1:
        st, hd, data = srv.request("POST", "/api/v1/uploads", body=csv_like(rng.randrange(1, 2000)),
                                   headers={"Content-Type": rng.choice(["text/csv", "application/octet-stream"])})
    elif kind == 2:
        st, hd, data = srv.request("POST", "/api/v1/jobs", body=junk(rng.randrange(1, 3000)),
                                   headers={"Content-Type": "application/json"})
    elif kind == 3:
        # valid JSON whose strings hold every kind of text an error message may quote
        r = axial()
        r["kind"] = junk(rng.randrange(1, 600)).decode("latin-1")
        r["model"]["sections"][0]["length"] = junk(rng.randrange(1, 600)).decode("latin-1")
        st, hd, data = srv.request("POST", "/api/v1/jobs", body=json.dumps(r).encode())
    elif kind == 4:
        r = axial()
        r["model"]["sections"][1]["outer_diameter"] = "8 " + "\u00e9\u20ac\U0001F600" * rng.randrange(1, 300)
        st, hd, data = srv.request("POST", "/api/v1/jobs", body=json.dumps(r, ensure_ascii=False).encode())
    else:
        sweep = b"params.modes," + junk(rng.randrange(1, 300)) + b"\n3,4\n"
        body = b'{"base":' + json.dumps(axial()).encode() + b',"sweep_csv":"' + \
            json.dumps(sweep.decode("latin-1"))[1:-1].encode() + b'"}'
        st, hd, data = srv.request("POST", "/api/v1/batches", body=body, headers={"Content-Type": "application/json"})
    if st >= 400:
        answers += 1
        if strict_error(data) is None:
            bad.append((i, st, data[:200]))
check("60 random binary uploads and bodies: every error answer is strict UTF-8 JSON {error:{code,message}}",
      answers >= 50 and not bad, (answers, bad[:3]))

# a message cut at its length limit inside a multi-byte character
r = axial()
r["kind"] = "\u20ac" * 400  # 1200 bytes: past the 512 of a message, cut inside a character
st, _, data = srv.request("POST", "/api/v1/jobs", body=json.dumps(r, ensure_ascii=False).encode())
check("an error quoting 400 three-byte characters is cut on a character boundary (valid JSON)",
      st == 422 and strict_error(data) is not None, (st, data[-80:]))

# ---- CSV cells (OWASP CSV injection) ------------------------------------------------------------
cells = ['=HYPERLINK("http://evil.example/?x="&A1;"click")', "+SUM(1+1)", "-2+3+cmd|' /C calc'!A0",
         "@SUM(1)", "plain"]  # (sweep cells are trimmed: a leading tab cannot reach the CSV)
sweep = "label\n" + "\n".join(c.replace('"', "'") for c in cells) + "\n"
st, b, _ = srv.json("POST", "/api/v1/batches", {"base": axial(), "sweep_csv": sweep})
check("a sweep over labels that look like formulas is accepted", st == 201, (st, b))
st, hd, data = srv.request("GET", "/api/v1/batches/%s?format=csv" % b["id"])
text = data.decode()
rows = text.splitlines()[1:]
check("the CSV summary has a row per case", st == 200 and len(rows) == len(cells), (st, text[:300]))
formula_rows = [r for r in rows if any(x in r for x in ("HYPERLINK", "SUM(1+1)", "cmd|", "@SUM"))]
check("every cell starting with = + - @ is quoted and prefixed with ' (OWASP)",
      len(formula_rows) == 4 and all(",\"'" in r for r in formula_rows), formula_rows)
check("no cell of the CSV starts with a formula character unquoted",
      not any(cell and cell[0] in "=+-@\t\r" for r in rows for cell in r.split(",")), rows)
check("plain text stays as it is", any(",plain," in r for r in rows), rows)

# ---- key limits: range-checked, never truncated --------------------------------------------------
for field, value in (("rate_per_min", 99999999999), ("rate_per_min", 4294967297), ("rate_per_min", 1000001),
                     ("rate_per_min", -1), ("rate_per_min", 1.5), ("rate_per_min", "10"),
                     ("max_active", 10000001), ("max_active", 2 ** 63 - 1), ("max_active", -5)):
    st, body, _ = srv.json("POST", "/api/v1/keys", {"role": "read", field: value})
    check("a key with %s = %r -> 422 invalid_value at path %s" % (field, value, field),
          st == 422 and is_error(body, "invalid_value", field), (st, body))
st, body, _ = srv.json("POST", "/api/v1/keys", {"role": "read", "rate_per_min": 1000000, "max_active": 10000000})
check("the largest limits are accepted (201)", st == 201, (st, body))
st, lst, _ = srv.json("GET", "/api/v1/keys")
k = [x for x in lst["keys"] if x["id"] == body["id"]]
check("  and stored exactly", k and k[0]["rate_per_min"] == 1000000 and k[0]["max_active"] == 10000000, k)
st, _, _ = srv.json("GET", "/api/v1/health")
check("the server still answers after all of this", st == 200, st)
rc = srv.stop()
check("the server stops cleanly (exit 0)", rc == 0, rc)
done()
