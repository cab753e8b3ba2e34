"""gid.Controller: a cycle from Python equals the Rust one to the last bit, the held posture
costs exactly gravity compensation, and tasks, targets and gains are addressed by name."""

import json
import subprocess

import numpy as np
import pytest

import gid


@pytest.mark.parametrize("scenario,seed", [("interaction", 7), ("panda-impedance", 3)])
def test_cycle_equals_rust_bit_for_bit(root, rust_bins, scenario, seed):
    path = root / "scenarios" / f"{scenario}.toml"
    rust = json.loads(subprocess.run(
        [str(rust_bins["controller_cycle"]), str(path), str(seed)],
        check=True, capture_output=True, text=True).stdout)
    c = gid.Controller.from_spec(path)
    out = c.compute(rust["q"], rust["v"])
    assert rust["status"] == "Ok" and out["report"]["status"] == "ok"
    assert np.array_equal(out["tau"], rust["tau"])
    assert np.array_equal(out["virtual_tau"], rust["virtual_tau"])
    if rust["wheel_torques"] is None:
        assert out["wheel_torques"] is None
    else:
        assert np.array_equal(out["wheel_torques"], rust["wheel_torques"])
    assert np.array_equal(out["contact_wrenches_world"].reshape(-1, 6),
                          np.array(rust["contact_wrenches_world"]).reshape(-1, 6))


def test_holding_the_initial_posture_is_gravity_compensation(root):
    # Every target is where the arm is and nothing moves: the impedance forces are zero, and
    # the torque is the model's g(q) (the file's compensation is gravity + Coriolis, zero at rest).
    c = gid.Controller.from_spec(root / "scenarios/panda-impedance.toml")
    q = c.initial_configuration
    out = c.compute(q, np.zeros(c.nv))
    g = c.model.gravity(q)
    # g(q) through the controller's compensation and through the model's own call: round-off
    # on torques O(20) N m (measured 4.8e-16 of the largest); 1e-12 of it.
    assert np.allclose(out["tau"], g, rtol=0, atol=1e-12 * np.abs(g).max())
    assert [lv["level"] for lv in out["report"]["levels"]] == sorted(
        lv["level"] for lv in out["report"]["levels"])


def test_targets_gains_and_enabling_by_task_name(root):
    c = gid.Controller.from_spec(root / "scenarios/panda-impedance.toml")
    assert c.task_names == ["hand", "posture"]
    q, v = c.initial_configuration, np.zeros(c.nv)
    rot, p = c.task_pose("hand", q)
    # A hand target 1 cm further along x: the hand's impedance pulls it that way, so the
    # torques do positive work along the hand's x velocity direction J_x.
    c.set_position_target("hand", p + [0.01, 0.0, 0.0])
    tau = c.compute(q, v)["tau"]
    g = c.model.gravity(q)
    jx = c.model.frame_jacobian("panda_hand", q)[3]
    assert jx @ np.linalg.solve(c.model.crba(q), tau - g) > 0
    # Twice the stiffness, twice the pull (the LCP is exact and no bound is active).
    assert c.task_dim("hand") == 6
    c.set_gains("hand", 300.0, 24.5)
    tau2 = c.compute(q, v)["tau"]
    # Round-off on torques O(20) N m, ulp 3.6e-15 (measured 1.1e-14); 1e-12.
    assert np.allclose(tau2 - g, 2 * (tau - g), rtol=0, atol=1e-12)
    # Off, the hand's pull is gone; on again, it is back.
    c.set_enabled("hand", False)
    assert not c.enabled("hand")
    # Gravity alone, to round-off as above (measured 1.1e-14 N m); 1e-12.
    assert np.allclose(c.compute(q, v)["tau"], g, rtol=0, atol=1e-12)
    c.set_enabled("hand", True)
    assert np.array_equal(c.compute(q, v)["tau"], tau2)
    c.set_pose_target("hand", rot, p)
    # The target where the hand is: gravity alone, as above (measured 1.1e-14 N m).
    assert np.allclose(c.compute(q, v)["tau"], g, rtol=0, atol=1e-12)


def test_bad_input_raises_naming_the_task_or_key(root, tmp_path):
    c = gid.Controller.from_spec(root / "scenarios/panda-impedance.toml")
    with pytest.raises(ValueError, match=r"unknown task 'elbow' \(the controller's tasks: hand, posture\)"):
        c.set_gains("elbow", 1.0, 1.0)
    with pytest.raises(ValueError, match=r"task 'hand': stiffness has 2 entries; expected 6"):
        c.set_gains("hand", [1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match=r"task 'hand': damping\[0\] = -1 must be non-negative"):
        c.set_gains("hand", 1.0, -1.0)
    with pytest.raises(ValueError, match=r"task 'posture': a position target does not fit"):
        c.set_position_target("posture", [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"sensed state: v has 3 entries"):
        c.compute(c.initial_configuration, [0.0, 0.0, 0.0])
    spec = tmp_path / "ctrl.toml"
    spec.write_text(f'urdf = "{root / "robots/panda.urdf"}"\n[[task]]\nname = "hand"\nlevel = 1\n'
                    'space = "pose"\nframe = "panda_palm"\nobjective = "impedance"\n'
                    'stiffness = 10.0\ndamping = 6.0\n')
    with pytest.raises(ValueError, match="panda_palm"):
        gid.Controller.from_spec(spec)
    with pytest.raises(ValueError, match="stiffnes"):
        gid.Controller.from_spec(spec.read_text().replace("panda_palm", "panda_hand")
                                 .replace("stiffness", "stiffnes"))
    ok = gid.Controller.from_spec(spec.read_text().replace("panda_palm", "panda_hand"))
    assert ok.task_names == ["hand"]
