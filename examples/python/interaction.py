"""The whole-body interaction experiment (paper VI-B) run from Python, as `gid run interaction`:
the base is pushed and twisted and the right hand pulled while head and hands are held. Prints
every check and a few log columns; overrides as `--set` does.

    python examples/python/interaction.py [KEY=VALUE ...]    # e.g. plant.mass_scale=1.1
"""

import json
import pathlib
import sys

import gid

ROOT = pathlib.Path(__file__).resolve().parents[2]
overrides = {}
for arg in sys.argv[1:]:
    key, _, value = arg.partition("=")
    overrides[key] = json.loads(value)

summary, log = gid.run(ROOT / "scenarios/interaction.toml", set=overrides)
print(f"{summary['scenario']}: {summary['duration_s']} s simulated in {summary['wall_time_s']:.1f} s "
      f"({summary['real_time_factor']:.1f}x real time)")
for c in summary["checks"]:
    verdict = "PASS" if c["pass"] else "FAIL"
    value = "no value" if c["value"] is None else f"{c['value']:12.6f}"
    print(f"  {verdict} {c['name']:<44} {value} (threshold {c['threshold']})")
for name, value in summary["metrics"].items():
    print(f"  metric {name} = {value}")
t = log["t [s]"]
print(f"log: {len(t)} rows, {len(log)} columns, e.g. {list(log)[1:4]}")
