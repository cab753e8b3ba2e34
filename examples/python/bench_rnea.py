"""The cost of calling `rnea` from Python: gid's binding against Pinocchio's `pinocchio.rnea` on the
same model and the same states, in one run, and gid's per-call overhead over the Rust call.

    pip install ./crates/py pin                 # gid's release build, and Pinocchio
    python examples/python/bench_rnea.py [URDF] [--states N] [--repeats R] [--json]

The model is the URDF (default: the 38-DOF humanoid, robots/humanoid38.urdf) on a free base, in
both libraries. Each timing is one pass over N seeded random states (q, v, a) (default 64) for
`--calls` calls in all; the time of the same Python loop with no call in it is subtracted, and the
median over R repeats (default 15) is reported. The libraries are timed in turn within each
repeat, so that they share the machine's load. The Rust time is `gid.Model.rnea_rust_ns`: the
same `rnea` of the same extension on the same states, looped in Rust (no Python, no checks), so
"overhead" is what the binding adds: argument parsing, the size and finiteness checks, and
the output array.

The libraries order a free joint's velocity differently (gid: v = [ω; v], Pinocchio: [v; ω], both
in the base frame) and may order sibling joints differently (Pinocchio sorts them by name):
`pinocchio_twin` maps every joint by name, and the script checks that both give the same torques
before it times them.
"""

import argparse
import json
import pathlib
import statistics
import sys
import timeit

import numpy as np

import gid
from pinocchio_twin import pinocchio_twin

ROOT = pathlib.Path(__file__).resolve().parents[2]


def scatter(x, index, n):
    """``out[index] = x`` in a new array of ``n`` entries."""
    out = np.empty(n)
    out[index] = x
    return out


def per_call_ns(stmt, env, calls, repeats_out, baseline=None):
    """Times ``stmt`` (one pass over the states) and appends its ns/call to ``repeats_out``."""
    passes = max(1, calls // len(env["S"]))
    t = timeit.Timer(stmt, globals=env).timeit(passes) / (passes * len(env["S"])) * 1e9
    repeats_out.append(t - (baseline or 0.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("urdf", nargs="?", default=str(ROOT / "robots/humanoid38.urdf"))
    ap.add_argument("--states", type=int, default=64, help="seeded random states (64)")
    ap.add_argument("--calls", type=int, default=20000, help="calls per timing (20000)")
    ap.add_argument("--repeats", type=int, default=15, help="timings per library (15)")
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = ap.parse_args()

    m = gid.Model.from_urdf(args.urdf, base="free")
    rng = np.random.default_rng(0)
    states = [(m.random_configuration(seed=k), rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nv))
              for k in range(args.states)]
    out = np.empty(m.nv)
    env = {"S": states, "rnea": m.rnea, "out": out}
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
        print("Pinocchio is not installed (pip install pin): gid alone", file=sys.stderr)
    if pin is not None:
        pm, iq, iv = pinocchio_twin(m, args.urdf)
        pd = pm.createData()
        pstates = [(scatter(q, iq, pm.nq), scatter(v, iv, pm.nv), scatter(a, iv, pm.nv))
                   for q, v, a in states]
        worst = max(np.abs(pin.rnea(pm, pd, *p)[iv] - m.rnea(*s)).max()
                    for s, p in zip(states, pstates))
        scale = max(np.abs(m.rnea(*s)).max() for s in states)
        if not worst <= 1e-9 * scale:
            sys.exit(f"gid and Pinocchio disagree: max |Δτ| = {worst:.3e} (|τ| up to {scale:.3e})")
        env.update({"P": pstates, "pin_rnea": pin.rnea, "pm": pm, "pd": pd})

    qs, vs, accs = ([s[i].tolist() for s in states] for i in range(3))
    rust_rounds = max(1, args.calls // args.states)
    t = {"loop": [], "gid": [], "gid_out": [], "pinocchio": [], "rust": []}
    for _ in range(args.repeats):
        per_call_ns("for q, v, a in S: pass", env, args.calls, t["loop"])
        loop = t["loop"][-1]
        per_call_ns("for q, v, a in S: rnea(q, v, a)", env, args.calls, t["gid"], loop)
        per_call_ns("for q, v, a in S: rnea(q, v, a, out=out)", env, args.calls, t["gid_out"], loop)
        if pin is not None:
            per_call_ns("for q, v, a in P: pin_rnea(pm, pd, q, v, a)", env, args.calls,
                      t["pinocchio"], loop)
        t["rust"].append(m.rnea_rust_ns(qs, vs, accs, rust_rounds))
    med = {k: statistics.median(x) for k, x in t.items() if x}
    res = {
        "model": m.name, "nq": m.nq, "nv": m.nv, "states": args.states, "repeats": args.repeats,
        "gid_python_ns": med["gid"], "gid_python_out_ns": med["gid_out"],
        "rust_ns": med["rust"], "gid_overhead_ns": med["gid"] - med["rust"],
        "gid_out_overhead_ns": med["gid_out"] - med["rust"],
    }
    if pin is not None:
        res["pinocchio_python_ns"] = med["pinocchio"]
        res["gid_over_pinocchio"] = med["gid"] / med["pinocchio"]
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{m.name} on a free base (nq = {m.nq}, nv = {m.nv}), rnea per call, median of "
          f"{args.repeats} timings over {args.states} states:")
    print(f"  gid, Python  m.rnea(q, v, a)           {med['gid']:9.0f} ns")
    print(f"  gid, Python  m.rnea(q, v, a, out=buf)  {med['gid_out']:9.0f} ns")
    if pin is not None:
        print(f"  Pinocchio, Python  pin.rnea(...)       {med['pinocchio']:9.0f} ns")
    print(f"  gid, Rust    rnea (no Python)          {med['rust']:9.0f} ns")
    if pin is not None:
        print(f"  gid / Pinocchio (Python calls): {res['gid_over_pinocchio']:.2f}")
    print(f"  binding overhead over the Rust call: {res['gid_overhead_ns']:.0f} ns "
          f"({res['gid_out_overhead_ns']:.0f} ns with out=)")


if __name__ == "__main__":
    main()
