#!/usr/bin/env python3
"""tests/http/test_etag.py: cached GET of a result (issue 18): every result answer carries an
ETag and Cache-Control "private, no-cache"; If-None-Match with that tag (alone, weak, in a list,
or "*") is 304 with no body and the same tag, any other tag 200; JSON and CSV have their own
tags; HEAD gives the headers without the body; hot answers are byte for byte the stored result;
the tag of a job's result survives a restart (it is the job id and the API version, so a client
keeps its copy across restarts and a new engine version is a new tag); a job with no result yet
answers 409 without a tag. RFC 9110 sec. 8.8.3 and 13.1.2 are the reference. Python 3 stdlib."""
import json
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, axial, check, done, heavy  # noqa: E402


def main():
    srv = Server(workers=1).start()
    st, j, _ = srv.submit(axial(), wait=60)
    check("a job succeeds", st in (200, 201) and j and j.get("status") == "succeeded", (st, j))
    url = "/api/v1/jobs/%s/result" % j["id"]
    st, h, body = srv.request("GET", url)
    tag = h.get("etag", "")
    check("the result is 200 with an ETag", st == 200 and tag.startswith('"') and tag.endswith('"') and
          len(tag) > 2 and " " not in tag, (st, h))
    check("Cache-Control: private, no-cache (revalidated, not no-store)",
          h.get("cache-control") == "private, no-cache", h.get("cache-control"))
    check("the body is the result JSON", st == 200 and isinstance(json.loads(body), dict))
    st2, h2, body2 = srv.request("GET", url)
    check("a hot answer is byte for byte the first, with the same tag", st2 == 200 and body2 == body and
          h2.get("etag") == tag and h2.get("content-type") == h.get("content-type"), (st2, h2))
    check("and keeps the security headers", h2.get("x-content-type-options") == "nosniff", h2)

    for label, inm in (("the tag", tag), ("the weak tag", "W/" + tag), ("a list holding the tag", '"x1", ' + tag),
                       ("*", "*")):
        st, hh, b = srv.request("GET", url, headers={"If-None-Match": inm})
        check("If-None-Match %s is 304 with no body and the tag" % label,
              st == 304 and b == b"" and hh.get("etag") == tag, (st, hh, b[:80]))
    st, hh, b = srv.request("GET", url, headers={"If-None-Match": '"%s-other"' % j["id"]})
    check("another tag is 200 with the body", st == 200 and b == body, (st, hh))
    st, hh, b = srv.request("GET", url, headers={"If-None-Match": tag[:-2] + '"'})
    check("a prefix of the tag is not the tag (200)", st == 200 and b == body, st)

    st, hc, csv = srv.request("GET", url + "?format=csv")
    ctag = hc.get("etag", "")
    check("CSV has its own tag", st == 200 and ctag and ctag != tag and b"," in csv, (st, hc, csv[:60]))
    st, hh, b = srv.request("GET", url + "?format=csv", headers={"If-None-Match": ctag})
    check("If-None-Match on CSV is 304", st == 304 and b == b"", st)
    st, hh, b = srv.request("GET", url + "?format=csv", headers={"If-None-Match": tag})
    check("the JSON tag does not match the CSV answer (200)", st == 200 and b == csv, st)

    st, hh, b = srv.request("HEAD", url)
    check("HEAD: 200, the tag, no body", st == 200 and hh.get("etag") == tag and b == b"", (st, hh))

    st, hh, b = srv.request("GET", "/api/v1/jobs/j00000000000000000000000/result",
                            headers={"If-None-Match": "*"})
    check("an unknown job is 404 even with If-None-Match: *", st == 404, st)
    st, jh, _ = srv.submit(heavy(18.385))
    if st in (200, 201) and jh.get("status") in ("queued", "running"):
        st, hh, b = srv.request("GET", "/api/v1/jobs/%s/result" % jh["id"])
        check("a job with no result yet is 409 without a tag", st == 409 and "etag" not in hh, (st, hh))
        srv.request("DELETE", "/api/v1/jobs/%s" % jh["id"])

    srv.stop()
    srv.start()
    st, hh, b = srv.request("GET", url, headers={"If-None-Match": tag})
    check("after a restart (cache empty) the same tag is 304", st == 304 and hh.get("etag") == tag, (st, hh))
    st, hh, b = srv.request("GET", url)
    check("and the body is the same bytes", st == 200 and b == body, st)
    srv.stop()
    check("the server log has no sanitizer report", "Sanitizer" not in srv.log_text())
    done()


if __name__ == "__main__":
    main()
