"""Rigid-body dynamics from Python: gid's RNEA, CRBA and ABA on the 38-DOF free-floating humanoid,
compared with Pinocchio's when it is installed (`pip install pin`), and the cost of one call.

    python examples/python/dynamics.py [URDF]

The two libraries order a free joint's velocity differently (gid: v = [ω; v], Pinocchio:
[v; ω], both in the base frame) and may order sibling joints differently (Pinocchio sorts them
by name): the script maps every joint by name before comparing.
"""

import pathlib
import sys
import timeit

import numpy as np

import gid
from pinocchio_twin import pinocchio_twin

ROOT = pathlib.Path(__file__).resolve().parents[2]
urdf = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "robots/humanoid38.urdf"

m = gid.Model.from_urdf(urdf, base="free")
rng = np.random.default_rng(0)
q = m.random_configuration(seed=1)
v, a, tau = (rng.uniform(-1.0, 1.0, m.nv) for _ in range(3))
print(f"{m.name}: nq = {m.nq}, nv = {m.nv}, {len(m.link_names)} links, {m.mass:.2f} kg")


def per_call_us(f, n=20000):
    """Median over 5 batches of the time per call [µs]."""
    return 1e6 * min(sorted(timeit.repeat(f, number=n, repeat=5))[2:3]) / n


timings = {
    "rnea": per_call_us(lambda: m.rnea(q, v, a)),
    "crba": per_call_us(lambda: m.crba(q)),
    "aba": per_call_us(lambda: m.aba(q, v, tau)),
}
print("gid (Python call):  " + ", ".join(f"{k} {t:.2f} µs" for k, t in timings.items()))

try:
    import pinocchio as pin
except ImportError:
    print("Pinocchio is not installed (pip install pin): no comparison")
    sys.exit(0)

pm, iq, iv = pinocchio_twin(m, urdf)
pd = pm.createData()
pq = np.empty(pm.nq)
pq[iq] = q


def to_pin(x):
    out = np.empty(pm.nv)
    out[iv] = x
    return out


pv, pa, ptau = to_pin(v), to_pin(a), to_pin(tau)
diff = {
    "rnea": np.abs(pin.rnea(pm, pd, pq, pv, pa)[iv] - m.rnea(q, v, a)).max(),
    "crba": np.abs(pin.crba(pm, pd, pq)[np.ix_(iv, iv)] - m.crba(q)).max(),
    "aba": np.abs(pin.aba(pm, pd, pq, pv, ptau)[iv] - m.aba(q, v, tau)).max(),
}
print("max |gid - Pinocchio|: " + ", ".join(f"{k} {d:.1e}" for k, d in diff.items()))
pt = {
    "rnea": per_call_us(lambda: pin.rnea(pm, pd, pq, pv, pa)),
    "crba": per_call_us(lambda: pin.crba(pm, pd, pq)),
    "aba": per_call_us(lambda: pin.aba(pm, pd, pq, pv, ptau)),
}
print("Pinocchio (Python):  " + ", ".join(f"{k} {t:.2f} µs" for k, t in pt.items()))
