"""Shared fixtures: the checkout, and the Rust programs the bindings are compared with (the `gid`
binary and the `controller_cycle` example), built once per session with cargo."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def cargo_env():
    env = dict(os.environ)
    # The profile .ci/run builds the bindings with: the dev profile at opt-level 2, which is the
    # `[profile.test]` that `cargo test --workspace` built, so nothing is compiled twice.
    env.setdefault("CARGO_PROFILE_DEV_OPT_LEVEL", "2")
    return env


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def rust_bins():
    """Paths of the `gid` binary and the `controller_cycle` example, built if needed."""
    subprocess.run(
        ["cargo", "build", "--quiet", "-p", "gid", "--bin", "gid",
         "-p", "gid-loop", "--example", "controller_cycle"],
        cwd=ROOT, env=cargo_env(), check=True,
    )
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT, env=cargo_env(), check=True, capture_output=True, text=True,
    )
    target = pathlib.Path(json.loads(meta.stdout)["target_directory"]) / "debug"
    return {"gid": target / "gid", "controller_cycle": target / "examples" / "controller_cycle"}
