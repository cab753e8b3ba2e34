#!/usr/bin/env python3
"""Times gid's dynamics against Pinocchio's C++ in the same run, and prints the ratios.

`gid model bench --json` and `tools/pinocchio_bench.cpp` use the same 64 seeded random states
scheme and the same timing loop (median over batches of the per-call time); the C++ is compiled
here with `g++ -O3 -march=native` against the headers of the `pin` wheel, so Pinocchio's algorithm
templates are instantiated at those flags (the anchor of issue 16), not taken from the wheel's
prebuilt library. Nothing is linked from the wheel: its Python module loads the URDF and writes
the model as a joint table that the C++ rebuilds (a Model filled by the wheel's library would have
the layout of the wheel's compile flags, not -march=native's).

Setup (once; nothing here is needed to build or test gid, and CI never runs it):
    creates target/pinbench/venv and `pip install pin==4.1.0 cmeel-eigen` into it (the pin wheel
    has Pinocchio's and Boost's headers, cmeel-eigen Eigen's), unless --python names an
    interpreter that already has them (add --eigen DIR when it has `pin` but not cmeel-eigen:
    `pip install --no-deps --target T cmeel-eigen`, then DIR = T/cmeel.prefix/include/eigen3).

Usage:
    python3 tools/pinocchio_bench.py [--gid target/release/gid] [--runs 3] [--budget 1.0]
        [--batches 200] [--python PY [--eigen DIR]] [--baseline GID] [URDF:fixed|free ...]
Default models: robots/humanoid38.urdf:free and robots/panda.urdf:fixed. Each run times gid, then
Pinocchio, alternately; the table gives the median over runs of gid/Pinocchio per algorithm and
the spread (min-max) of the per-run ratios. --json prints every run's numbers as well.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import statistics
import subprocess
import sys
import sysconfig
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WORK = ROOT / "target" / "pinbench"
ALGOS = ["rnea", "crba", "aba", "jacobians"]
# The `pin` wheel ships Pinocchio's and Boost's headers but not Eigen's: cmeel-eigen (the `build`
# extra of eigenpy) brings them.
HEADER_WHEELS = ["cmeel-eigen>=3.4.1"]


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, text=True, **kw)


def venv_python(pin_version: str) -> Path:
    venv = WORK / "venv"
    py = venv / "bin" / "python"
    if not py.exists():
        run([sys.executable, "-m", "venv", str(venv)])
    ok = subprocess.run([str(py), "-c", "import pinocchio"], capture_output=True).returncode == 0
    headers = subprocess.run(
        [str(py), "-m", "pip", "show", "-q", *HEADER_WHEELS], capture_output=True
    ).returncode == 0
    if not (ok and headers):
        run([str(py), "-m", "pip", "install", "-q", f"pin=={pin_version}", *HEADER_WHEELS])
    return py


def wheel_paths(py: Path, eigen_dir: str | None = None) -> dict:
    """Include and library directories of the `pin` wheel and of the cmeel wheels it depends on
    (eigen, boost, urdfdom, console_bridge, ...), all under site-packages/cmeel.prefix; Eigen's
    from `eigen_dir` when given (a directory with Eigen/Core)."""
    code = (
        "import json, sysconfig, pinocchio;"
        "print(json.dumps({'site': sysconfig.get_paths()['purelib'],"
        " 'version': pinocchio.__version__}))"
    )
    info = json.loads(run([str(py), "-c", code], capture_output=True).stdout)
    prefix = Path(info["site"]) / "cmeel.prefix"
    inc = prefix / "include"
    lib = prefix / "lib"
    needed = [
        inc / "pinocchio" / "multibody.hpp",
        inc / "boost" / "version.hpp",
    ]
    eigen_dirs = [Path(eigen_dir)] if eigen_dir else [inc / "eigen3", inc]
    eigen = [d for d in eigen_dirs if (d / "Eigen" / "Core").exists()]
    if eigen_dir and not eigen:
        sys.exit(f"--eigen {eigen_dir}: no Eigen/Core there")
    missing = [str(p) for p in needed if not p.exists()]
    if missing or not eigen:
        # Fall back on the system's headers (Debian: apt-get install libeigen3-dev libboost-dev).
        sys_eigen = Path("/usr/include/eigen3")
        if not eigen and (sys_eigen / "Eigen" / "Core").exists():
            eigen = [sys_eigen]
        if missing or not eigen:
            sys.exit(
                f"headers not found in the wheels under {prefix}: {missing or ['Eigen/Core']}; "
                f"pip install {' '.join(HEADER_WHEELS)}"
            )
    return {"inc": inc, "eigen": eigen[0], "lib": lib, "version": info["version"]}


def build(paths: dict) -> Path:
    src = ROOT / "tools" / "pinocchio_bench.cpp"
    exe = WORK / f"pinocchio_bench-{paths['version']}"
    if exe.exists() and exe.stat().st_mtime > src.stat().st_mtime:
        return exe
    cxx = os.environ.get("CXX", "g++")
    cmd = [
        "nice", cxx, "-O3", "-march=native", "-DNDEBUG", "-std=c++17",
        # The interface definitions of pinocchio's CMake targets (lib/cmake/pinocchio), less
        # PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION: the algorithms are instantiated here.
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
        "-Wno-deprecated-declarations",
        "-I", str(paths["inc"]), "-isystem", str(paths["eigen"]),
        str(src), "-o", str(exe),
    ]
    print("compiling:", " ".join(cmd), file=sys.stderr)
    run(cmd)
    return exe


def gid_bench(gid: Path, urdf: str, base: str, budget: float, batches: int) -> dict:
    out = run(
        [str(gid), "model", "bench", urdf, "--base", base, "--json",
         "--budget", str(budget), "--batches", str(batches)],
        capture_output=True,
    ).stdout
    return json.loads(out)


DUMP = r"""
import sys, numpy as np, pinocchio as pin
urdf, base, out = sys.argv[1:4]
m = (pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()) if base == "free"
     else pin.buildModelFromUrdf(urdf))
with open(out, "w") as f:
    for j in range(1, m.njoints):
        jm, M, Y = m.joints[j], m.jointPlacements[j], m.inertias[j]
        kind = jm.shortname()
        axis = getattr(jm, "axis", np.zeros(3)) if "Unaligned" in kind else np.zeros(3)
        lo = hi = 0.0
        if jm.nq == 1:
            lo, hi = m.lowerPositionLimit[jm.idx_q], m.upperPositionLimit[jm.idx_q]
        I = Y.inertia
        vals = [*M.rotation.flatten(), *M.translation, *axis, Y.mass, *Y.lever,
                I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2], lo, hi]
        f.write(f"{m.names[j]} {kind} {m.parents[j]} " + " ".join(repr(float(x)) for x in vals)
                + "\n")
"""


def dump_model(py: Path, urdf: str, base: str) -> Path:
    """The model as Pinocchio's URDF parser builds it, one joint a line, for the C++ to rebuild."""
    out = WORK / (Path(urdf).stem + f"_{base}.txt")
    run([str(py), "-c", DUMP, urdf, base, str(out)])
    return out


def pin_bench(exe: Path, table: Path, base: str, budget: float, batches: int) -> dict:
    out = run([str(exe), str(table), base, str(budget), str(batches)], capture_output=True).stdout
    return json.loads(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("models", nargs="*",
                    default=["robots/humanoid38.urdf:free", "robots/panda.urdf:fixed"])
    ap.add_argument("--gid", default=str(ROOT / "target" / "release" / "gid"))
    ap.add_argument("--baseline", help="a second gid binary (e.g. a build of an older commit), "
                    "timed in the same runs for before/after ratios")
    ap.add_argument("--python", help="an interpreter with `pin` (default: target/pinbench/venv)")
    ap.add_argument("--eigen", help="an Eigen include directory (with Eigen/Core), for an "
                    "interpreter whose wheels have none (e.g. `pip install --no-deps --target DIR "
                    "cmeel-eigen`, then DIR/cmeel.prefix/include/eigen3)")
    ap.add_argument("--pin-version", default="4.1.0")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--budget", type=float, default=1.0, help="seconds per algorithm per run")
    ap.add_argument("--batches", type=int, default=200)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    WORK.mkdir(parents=True, exist_ok=True)
    gid = Path(args.gid)
    if not gid.exists():
        sys.exit(f"{gid} does not exist: build it with `cargo build --release -p gid`")
    py = Path(args.python) if args.python else venv_python(args.pin_version)
    paths = wheel_paths(py, args.eigen)
    exe = build(paths)
    report = []
    for spec in args.models:
        urdf, _, base = spec.rpartition(":")
        if base not in ("fixed", "free") or not urdf:
            sys.exit(f"model {spec!r}: expected URDF:fixed or URDF:free")
        if not Path(urdf).exists():
            sys.exit(f"model {spec!r}: {urdf} does not exist")
        table = dump_model(py, urdf, base)
        runs = []
        for _ in range(args.runs):
            g = gid_bench(gid, urdf, base, args.budget, args.batches)
            p = pin_bench(exe, table, base, args.budget, args.batches)
            if (g["nq"], g["nv"]) != (p["nq"], p["nv"]):
                sys.exit(f"{urdf}: gid nq/nv {g['nq']}/{g['nv']} != Pinocchio's {p['nq']}/{p['nv']}")
            r = {"gid": g, "pinocchio": p}
            if args.baseline:
                r["baseline"] = gid_bench(Path(args.baseline), urdf, base, args.budget,
                                          args.batches)
            runs.append(r)
        rows = []
        for a in ALGOS:
            gs = [r["gid"][a]["median_ns"] for r in runs]
            ps = [r["pinocchio"][a]["median_ns"] for r in runs]
            ratios = [x / y for x, y in zip(gs, ps)]
            extra = {}
            if args.baseline:
                bs = [r["baseline"][a]["median_ns"] for r in runs]
                br = [x / y for x, y in zip(bs, ps)]
                extra = {"base_ns": statistics.median(bs), "base_ratio": statistics.median(br),
                         "base_min": min(br), "base_max": max(br)}
            rows.append({
                **extra,
                "algo": a,
                "gid_ns": statistics.median(gs),
                "pin_ns": statistics.median(ps),
                "ratio": statistics.median(ratios),
                "ratio_min": min(ratios),
                "ratio_max": max(ratios),
            })
        report.append({"urdf": urdf, "base": base, "nv": runs[0]["gid"]["nv"], "rows": rows,
                       "runs": runs})
        print(f"{urdf} ({base}, nv = {runs[0]['gid']['nv']}), {args.runs} runs, "
              f"Pinocchio {paths['version']} g++ -O3 -march=native:")
        head = f"  {'algo':<10} {'gid ns':>9} {'pin ns':>9} {'ratio':>6}  (min-max)"
        if args.baseline:
            head += f"   {'base ns':>9} {'ratio':>6}  (min-max)"
        print(head)
        for r in rows:
            line = (f"  {r['algo']:<10} {r['gid_ns']:>9.0f} {r['pin_ns']:>9.0f} {r['ratio']:>6.3f}"
                    f"  ({r['ratio_min']:.3f}-{r['ratio_max']:.3f})")
            if args.baseline:
                line += (f"   {r['base_ns']:>9.0f} {r['base_ratio']:>6.3f}"
                         f"  ({r['base_min']:.3f}-{r['base_max']:.3f})")
            print(line)
        sys.stdout.flush()
    if args.json:
        print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
