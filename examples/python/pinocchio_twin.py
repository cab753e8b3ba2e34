"""The Pinocchio model of a URDF gid has read on a free base, with the index maps between the
two layouts (by joint name; the free joint's linear and angular halves swap in v). Shared by
the examples that compare gid with Pinocchio (`dynamics.py`, `bench_rnea.py`)."""
import numpy as np


def pinocchio_twin(m, urdf):
    """Pinocchio's model of the same URDF on a free base, and index maps gid -> Pinocchio.

    Returns ``(pm, iq, iv)`` with ``pinocchio_q[iq] = gid_q`` and ``pinocchio_v[iv] = gid_v``
    (so ``gid_v = pinocchio_v[iv]``).
    """
    import pinocchio as pin

    pm = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    iq = np.zeros(m.nq, dtype=int)
    iv = np.zeros(m.nv, dtype=int)
    iq[:7] = np.arange(7)
    iv[:6] = [3, 4, 5, 0, 1, 2]
    for name in m.joint_names[1:]:
        j = pm.joints[pm.getJointId(name)]
        iq[m.idx_q(name)] = j.idx_q
        iv[m.idx_v(name)] = j.idx_v
    return pm, iq, iv
