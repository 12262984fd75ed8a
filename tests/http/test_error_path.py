"""tests/http/test_error_path.py: a job that fails on an input only the engine can judge says
which input in its error: error.path of the job JSON (stored in the jobs table's error_path
column), with a message saying what to change. The case: modal.lateral on a 30 m collar,
clamped at the top and pinned at the bit, under a WOB of 1e6 N, ten times its first critical
load (Euler for clamped-pinned: 2.05 pi^2 EI / L^2 = 2.0e5 N for a 6.75 x 2.8125 in collar),
fails with path params.wob; a valid job has no error at all."""
import copy
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done  # noqa: E402

REQ = {
    "kind": "modal.lateral",
    "model": {
        "material": {"youngs_modulus": "210 GPa", "shear_modulus": "81 GPa",
                     "density": "7800 kg/m3", "poisson_ratio": 0.3},
        "sections": [{"name": "collar", "length": "30 m", "outer_diameter": "6.75 in",
                      "inner_diameter": "2.8125 in"}],
        "top": {"lateral": {"boundary": "clamped"}},
        "bit": {"lateral": "pinned"},
    },
    "params": {"modes": 2, "wob": "1e6 N"},
}


def main():
    s = Server()
    s.start()
    st, j, _ = s.submit(REQ)
    check("buckled BHA: job accepted", st in (200, 201, 202), "status %s %s" % (st, j))
    jid = j.get("id") if isinstance(j, dict) else None
    if jid:
        j = s.wait_job(jid)
        err = j.get("error") if isinstance(j, dict) else None
        check("buckled BHA: the job failed", j and j.get("status") == "failed", str(j))
        check("buckled BHA: error.path names params.wob",
              isinstance(err, dict) and err.get("path") == "params.wob", str(err))
        check("buckled BHA: the message says what to change",
              isinstance(err, dict) and "lower" in err.get("message", ""), str(err))
    ok = copy.deepcopy(REQ)
    ok["params"]["wob"] = "1e4 N"
    st, j, _ = s.submit(ok)
    jid = j.get("id") if isinstance(j, dict) else None
    if jid:
        j = s.wait_job(jid)
    check("valid BHA: succeeded without an error", isinstance(j, dict) and j.get("status") == "succeeded"
          and "error" not in j, str(j)[:300])
    s.stop()
    done()


if __name__ == "__main__":
    main()
