"""gid.Model: the same numbers as `gid model eval` to the last bit, the identities of rigid-body
dynamics, and bad input raising with the joint, link or key named."""

import json
import subprocess

import numpy as np
import pytest

import gid

ROBOTS = [
    # (URDF, base, locked joints)
    ("robots/panda.urdf", "fixed", []),
    ("robots/humanoid38.urdf", "free", []),
    ("robots/mobile21.urdf", "planar", ["l_wheel_joint", "r_wheel_joint"]),
]


def states(model, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        q = model.random_configuration(seed * 100 + k)
        v, a, tau = (rng.uniform(-1.0, 1.0, model.nv) for _ in range(3))
        out.append((q, v, a, tau))
    return out


@pytest.mark.parametrize("urdf,base,lock", ROBOTS)
def test_equals_cli_model_eval_bit_for_bit(root, rust_bins, tmp_path, urdf, base, lock):
    m = gid.Model.from_urdf(root / urdf, base=base, lock=lock)
    sts = states(m, 3, seed=len(urdf))
    path = tmp_path / "states.json"
    # json writes floats in shortest round-trip form: the CLI reads the same f64s.
    path.write_text(json.dumps({"states": [
        {"q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "tau": t.tolist()}
        for q, v, a, t in sts]}))
    cmd = [str(rust_bins["gid"]), "model", "eval", str(root / urdf), "--states", str(path),
           "--base", base]
    if lock:
        cmd += ["--lock", ",".join(lock)]
    out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    results = out["results"]
    assert len(results) == len(sts)
    for (q, v, a, tau), r in zip(sts, results):
        assert np.array_equal(m.rnea(q, v, a), r["rnea"])
        assert np.array_equal(m.crba(q), r["mass_matrix"])
        assert np.array_equal(m.gravity(q), r["gravity"])
        assert np.array_equal(m.aba(q, v, tau), r["aba"])
        assert np.array_equal(m.com(q), r["com"])
        assert m.mass == r["mass"]
        assert set(r["frames"]) == set(m.link_names)
        for name, f in r["frames"].items():
            rot, trans = m.frame_placement(name, q)
            assert np.array_equal(rot, f["rotation"]), name
            assert np.array_equal(trans, f["translation"]), name
            assert np.array_equal(m.frame_jacobian(name, q), f["jacobian"]), name


@pytest.mark.parametrize("urdf,base,lock", ROBOTS)
def test_dynamics_identities(root, urdf, base, lock):
    m = gid.Model.from_urdf(root / urdf, base=base, lock=lock)
    for q, v, a, _ in states(m, 2, seed=5):
        h = m.crba(q)
        # CRBA fills both triangles from the same products (measured exactly symmetric); 1e-12
        # of the largest entry allows another order of the sums.
        assert np.allclose(h, h.T, rtol=0, atol=1e-12 * np.abs(h).max())
        assert np.all(np.linalg.eigvalsh(h) > 0)
        # RNEA = H a + b, with b = RNEA(q, v, 0) and g = RNEA(q, 0, 0).
        b = m.rnea(q, v, np.zeros(m.nv))
        tau = m.rnea(q, v, a)
        scale = 1.0 + np.abs(tau).max()
        # Two recursions against a matrix product: round-off on torques up to 770 N m
        # (measured 5e-16 of the scale; gravity against RNEA at rest exactly equal); 1e-12.
        assert np.allclose(tau, h @ a + b, rtol=0, atol=1e-12 * scale)
        assert np.allclose(m.gravity(q), m.rnea(q, np.zeros(m.nv), np.zeros(m.nv)), rtol=0,
                           atol=1e-12 * scale)
        # ABA inverts RNEA: ε cond(H) |q̈| ≈ 1e-10 at cond(H) ≤ 4.6e5 (measured 8e-12); 1e-9.
        assert np.allclose(m.aba(q, v, tau), a, rtol=0, atol=1e-9)


def test_jacobian_is_the_derivative_of_the_placement(root):
    m = gid.Model.from_urdf(root / "robots/humanoid38.urdf", base="free")
    q = m.random_configuration(11)
    link = m.link_names[-1]
    jac = m.frame_jacobian(link, q)
    eps = 1e-6
    for k in range(m.nv):
        dv = np.zeros(m.nv)
        dv[k] = eps
        r1, p1 = m.frame_placement(link, m.integrate(q, dv))
        r0, p0 = m.frame_placement(link, m.integrate(q, -dv))
        # Linear rows: the origin's velocity; angular rows: from the rotation's derivative.
        lin = (p1 - p0) / (2 * eps)
        w = (r1 - r0) / (2 * eps) @ m.frame_placement(link, q)[0].T
        ang = np.array([w[2, 1], w[0, 2], w[1, 0]])
        # Central differences at eps = 1e-6: round-off ε |p| / eps ≈ 2e-10 on placements O(1),
        # truncation eps² |p‴| ≈ 1e-11 (measured 1.3e-10); 1e-8, where a wrong column is O(0.1).
        assert np.allclose(jac[3:, k], lin, rtol=0, atol=1e-8), k
        assert np.allclose(jac[:3, k], ang, rtol=0, atol=1e-8), k


def test_integrate_and_difference_are_inverse(root):
    m = gid.Model.from_urdf(root / "robots/humanoid38.urdf", base="free")
    q0 = m.random_configuration(1)
    v = np.random.default_rng(2).uniform(-0.5, 0.5, m.nv)
    q1 = m.integrate(q0, v)
    # Round-off on unit quaternions and velocities O(1) (measured 1.1e-16 and 3.9e-16); 1e-12
    # and 1e-13.
    assert np.linalg.norm(q1[3:7]) == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(m.difference(q0, q1), v, rtol=0, atol=1e-13)
    assert np.array_equal(m.neutral()[3:7], [0.0, 0.0, 0.0, 1.0])
    assert np.array_equal(m.random_configuration(7), m.random_configuration(7))


def test_bad_input_raises_naming_what_is_wrong(root, tmp_path):
    m = gid.Model.from_urdf(root / "robots/humanoid38.urdf", base="free")
    q, z = m.neutral(), np.zeros(m.nv)
    with pytest.raises(ValueError, match=r"^q has 38 entries; the model expects 39$"):
        m.rnea(q[:-1], z, z)
    with pytest.raises(ValueError, match=r"v\[2\] is not finite"):
        m.rnea(q, np.where(np.arange(m.nv) == 2, np.nan, 0.0), z)
    bad = q.copy()
    bad[3:7] = [0.0, 0.0, 0.0, 2.0]
    with pytest.raises(ValueError, match="root_joint"):
        m.crba(bad)
    with pytest.raises(ValueError, match="frame 'no_such_link' does not exist"):
        m.frame_placement("no_such_link", q)
    with pytest.raises(ValueError, match="unknown reference 'body'"):
        m.frame_jacobian(m.link_names[1], q, reference="body")
    with pytest.raises(ValueError, match="unknown base 'wheels'"):
        gid.Model.from_urdf(root / "robots/panda.urdf", base="wheels")
    with pytest.raises(ValueError, match="not_a_joint"):
        gid.Model.from_urdf(root / "robots/panda.urdf", lock=["not_a_joint"])
    with pytest.raises(OSError, match="missing.urdf"):
        gid.Model.from_urdf(tmp_path / "missing.urdf")
    urdf = tmp_path / "neg.urdf"
    urdf.write_text(
        '<robot name="r"><link name="a"/><link name="b"><inertial><mass value="-1"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    with pytest.raises(ValueError, match=r"neg\.urdf.*'b'"):
        gid.Model.from_urdf(urdf)
