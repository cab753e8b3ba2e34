"""gid.run and gid.ClosedLoop: a short run from Python gives the same summary as `gid run` with
the same settings, and a push applied from Python moves the hand along it and lets it return."""

import json
import subprocess

import numpy as np
import pytest

import gid

# A short panda-impedance run that still exercises the hand push (1 s to 3 s) with an override.
SETTINGS = {"events.hand_push.force": [25.0, 0.0, 0.0], "plant.mass_scale": 1.05}
DURATION = 4.0
# The metrics measured on the wall clock, which no two runs share.
WALL_CLOCK = ("gid_mean_us", "closed_loop_real_time_factor")


def test_run_gives_the_summary_of_gid_run(root, rust_bins, tmp_path):
    summary, log = gid.run(root / "scenarios/panda-impedance.toml", set=SETTINGS, duration=DURATION)
    cmd = [str(rust_bins["gid"]), "run", str(root / "scenarios/panda-impedance.toml"),
           "--out", str(tmp_path), "--duration", str(DURATION)]
    for k, v in SETTINGS.items():
        cmd += ["--set", f"{k}={json.dumps(v)}"]
    subprocess.run(cmd, check=False, capture_output=True)
    cli = json.loads((tmp_path / "summary.json").read_text())
    assert summary["scenario"] == cli["scenario"] == "panda-impedance"
    assert summary["duration_s"] == cli["duration_s"] == DURATION
    for m in (summary["metrics"], cli["metrics"]):
        for k in WALL_CLOCK:
            assert m.pop(k) > 0
    assert summary["metrics"] == cli["metrics"]
    assert summary["checks"] == cli["checks"]
    assert any(c["name"].startswith("hand_push") for c in summary["checks"])
    # The log: one numpy column per header of log.csv, the same numbers.
    header, *rows = (tmp_path / "log.csv").read_text().splitlines()
    assert list(log) == header.split(",")
    # An empty cell is a value with no meaning at that row (NaN in the columns).
    csv = np.array([[float(x) if x else np.nan for x in r.split(",")] for r in rows])
    assert np.array_equal(np.column_stack(list(log.values())), csv, equal_nan=True)


def test_run_refuses_bad_overrides_naming_the_key(root):
    sc = root / "scenarios/panda-impedance.toml"
    with pytest.raises(ValueError, match="unknown key 'plant.mass_scal'"):
        gid.run(sc, set={"plant.mass_scal": 1.0})
    with pytest.raises(ValueError, match="'plant.mass_scale' is a number, not 'heavy'"):
        gid.run(sc, set={"plant.mass_scale": "heavy"})
    with pytest.raises(ValueError, match="'events.hand_push.force' is a number, not 'x'"):
        gid.run(sc, set={"events.hand_push.force": ["x", 0, 0]})


def test_a_push_from_python_moves_the_hand_along_it_and_it_returns(root):
    lp = gid.ClosedLoop.from_scenario(root / "scenarios/panda-impedance.toml",
                                      set={"events.hand_push.start": 100.0,
                                           "events.elbow_push.start": 100.0})
    lp.run_for(0.3)
    _, p0 = lp.frame_pose("panda_hand")
    # The hand is the top level: under a steady force F its 6D impedance (k = 150 /s² per unit
    # operational mass) settles at x = Λ⁻¹ F / k, Λ⁻¹ = J H⁻¹ Jᵀ of the controller's model,
    # computed here from the bindings' dynamics (4.3 cm along the push).
    c = lp.controller
    q = lp.sensors()["estimated_q"]
    jac = c.model.frame_jacobian("panda_hand", q)
    wrench = np.array([0.0, 0.0, 0.0, 0.0, 20.0, 0.0])
    want = (jac @ np.linalg.solve(c.model.crba(q), jac.T) @ wrench)[3:] / 150.0
    lp.apply("poke", "panda_hand", force=[0.0, 20.0, 0.0], duration=0.8, ramp=0.1)
    lp.run_for(0.7)
    force, _ = lp.interaction_wrench("poke")
    # Between the ramps: the full 20 N (to approx's default 1e-6 relative and 1e-12 absolute).
    assert force == pytest.approx([0.0, 20.0, 0.0])
    _, p1 = lp.frame_pose("panda_hand")
    # 0.6 s of full force on the critically damped 12.2 rad/s loop: settled to
    # (1 + ωt) e^{−ωt} = 0.6 %. The plant adds what the model leaves out, the drives' gear
    # springs (1e4 N m/rad on the large drives, 3e3 on the small: a milliradian or more per
    # 10 N m of push torque) and the IJUs: along the push measured 1.3 % off, 3 % allowed;
    # across it a few millimetres (measured 3.7 mm in all), 5 mm.
    assert abs((p1 - p0)[1] - want[1]) < 0.03 * want[1]
    assert np.linalg.norm(p1 - p0 - want) < 5e-3
    lp.remove("poke")
    lp.run_for(2.0)
    _, p2 = lp.frame_pose("panda_hand")
    # Back: the impedance's own decay is (1 + ωt) e^{−ωt} ≈ 6e-10 of the 4 cm after 2 s; what is
    # left (measured 0.15 mm) is the plant's departure from the model, as above; 1 mm, within
    # the scenario file's own 5 mm return check.
    assert np.linalg.norm(p2 - p0) < 1e-3
    s = lp.sensors()
    assert len(s["encoder_counts"]) == len(s["drive_names"]) == len(s["joint_torque"])
    assert len(s["estimated_q"]) == lp.controller.nq
    truth = lp.truth()
    # The same clock read twice (measured equal).
    assert truth["t"] == lp.time and len(truth["q"]) == lp.plant_model.nq
    # One GID cycle per control period: 3100 in the 3.1 s run (measured; time / dt is
    # 3099.9999999996 from the clock's summed round-off); one cycle either way.
    assert lp.stats()["gid_cycles"] == pytest.approx(lp.time / lp.control_dt, abs=1)
    with pytest.raises(ValueError, match="no interaction named 'poke'"):
        lp.remove("poke")
    with pytest.raises(ValueError, match="no_link"):
        lp.apply("bad", "no_link", force=[1.0, 0.0, 0.0])


def test_a_loop_from_a_robot_file_and_a_controller(root):
    robot = root / "robots/panda.toml"
    c = gid.Controller.from_spec(root / "scenarios/panda-impedance.toml", robot=robot)
    lp = gid.ClosedLoop(robot, c)
    with pytest.raises(ValueError, match="moved into a ClosedLoop"):
        c.compute(c.initial_configuration, np.zeros(7 + 2))
    lp.controller.set_gains("hand", 75.0, 17.0)
    lp.step(400)
    # 400 board periods summed: round-off of ~400 additions, ~1e-14 relative; 1e-12.
    assert lp.time == pytest.approx(400 * lp.board_dt, rel=1e-12)
    assert lp.report()["report"]["status"] == "ok"
