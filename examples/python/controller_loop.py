"""A controller loop from Python: the Panda's hand held by impedance in gid's closed loop (plant,
IJUs, GID), pushed sideways from Python, with the hand's position error (plant truth) plotted
with matplotlib when it is installed, else printed.

    python examples/python/controller_loop.py [OUT.png]
"""

import pathlib
import sys

import numpy as np

import gid

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios/panda-impedance.toml"

# The scenario's robot, task set and posture, without its own events: this script pushes.
lp = gid.ClosedLoop.from_scenario(SCENARIO, set={"events.hand_push.start": 1e5,
                                                 "events.elbow_push.start": 1e5})
print(lp, "tasks:", lp.controller.task_names)
_, hand0 = lp.frame_pose("panda_hand")
# 15 N sideways on the hand from 0.5 s to 2.0 s, 0.1 s ramps.
lp.apply("push", "panda_hand", force=[0.0, 15.0, 0.0], start=0.5, duration=1.5, ramp=0.1)

t, err, elbow = [], [], []
_, elbow0 = lp.frame_pose("panda_link4")
while lp.time < 4.0:
    lp.run_for(0.01)
    t.append(lp.time)
    err.append(lp.frame_pose("panda_hand")[1] - hand0)
    elbow.append(np.linalg.norm(lp.frame_pose("panda_link4")[1] - elbow0))
err = np.array(err)
i = int(np.argmax(np.abs(err[:, 1])))
print(f"hand: largest y error {1e3 * err[i, 1]:.1f} mm at t = {t[i]:.2f} s; "
      f"at the end |error| = {1e3 * np.linalg.norm(err[-1]):.2f} mm; GID {lp.stats()['gid_cycles']} cycles, "
      f"status {lp.report()['report']['status']}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    for k in range(0, len(t), 25):
        print(f"t = {t[k]:5.2f} s  hand error [mm] = {np.round(1e3 * err[k], 2)}")
    sys.exit(0)

out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("controller_loop.png")
fig, ax = plt.subplots(figsize=(8, 4))
for k, axis in enumerate("xyz"):
    ax.plot(t, 1e3 * err[:, k], label=f"hand {axis}")
ax.plot(t, 1e3 * np.array(elbow), "--", label="elbow |travel|")
ax.axvspan(0.5, 2.0, alpha=0.1, label="15 N push")
ax.set_xlabel("t [s]")
ax.set_ylabel("error from the start [mm]")
ax.set_title("Panda hand held by impedance (gid closed loop, from Python)")
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=100)
print("wrote", out)
