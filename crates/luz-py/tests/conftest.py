"""Shared fixtures: the `luz` tool whose --json output the bindings are checked against."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def luz_tool():
    """Runs the built `luz` binary (LUZ_BIN, or target/release/luz) and parses its --json."""
    exe = pathlib.Path(os.environ.get("LUZ_BIN", REPO / "target" / "release" / "luz"))
    if not exe.exists():
        pytest.skip(f"the luz binary {exe} is not built (cargo build --release -p luz-cli)")

    def run(*args):
        out = subprocess.run(
            [str(exe), *map(str, args), "--json"], check=True, capture_output=True, text=True
        )
        return json.loads(out.stdout)

    return run
