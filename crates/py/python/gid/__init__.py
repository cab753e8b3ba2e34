"""gid from Python: rigid-body dynamics, the GID whole-body force controller and the closed loop.

The native module ``gid._gid`` is built from ``crates/py`` (``pip install ./crates/py``). Arrays
are numpy ``float64``; errors are Python exceptions carrying the Rust error's message
(``ValueError`` for bad input, naming the file, key, joint, link or task; ``OSError`` for a file
that cannot be read).

>>> import gid
>>> m = gid.Model.from_urdf("robots/panda.urdf")
>>> q = m.neutral()
>>> tau = m.rnea(q, [0.0] * m.nv, [0.0] * m.nv)   # the gravity torques at rest
"""

from ._gid import ClosedLoop, Controller, Model, __version__, run

__all__ = ["Model", "Controller", "ClosedLoop", "run", "__version__"]
