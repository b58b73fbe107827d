"""Shared fixtures: the repository, its scenes, and the `sim` CLI the bindings are
checked against (the same library, so the same scene and seed must give the same JSON).
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

import grasplab

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"


def _find_sim() -> Path | None:
    """The `sim` binary: $GRASPLAB_SIM, else the release build in $CARGO_TARGET_DIR or
    the checkout's target/."""
    if os.environ.get("GRASPLAB_SIM"):
        return Path(os.environ["GRASPLAB_SIM"])
    dirs = [os.environ.get("CARGO_TARGET_DIR"), REPO / "target"]
    for d in dirs:
        if d and (Path(d) / "release" / "sim").is_file():
            return Path(d) / "release" / "sim"
    return None


@pytest.fixture(scope="session")
def sim() -> Path:
    """The `sim` binary. Missing: the test is skipped, unless GRASPLAB_REQUIRE_SIM=1 (as
    `python/ci.sh` sets, after building it), where it fails."""
    path = _find_sim()
    if path is None or not path.is_file():
        msg = "the sim binary was not found (cargo build --release --bin sim, or set GRASPLAB_SIM)"
        if os.environ.get("GRASPLAB_REQUIRE_SIM") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return path


class SimRun:
    """What one `sim` invocation gave."""

    def __init__(self, proc: subprocess.CompletedProcess[str], out: Path) -> None:
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.stderr = proc.stderr
        self.out = out

    def json(self, name: str) -> object:
        """A JSON file the run wrote into its --out directory."""
        with open(self.out / name, encoding="utf-8") as f:
            return json.load(f)

    def error(self) -> str:
        """The one-line reason of a refused run, without the CLI's `error: ` prefix."""
        assert self.returncode == 1, (self.returncode, self.stdout, self.stderr)
        line = self.stderr.strip()
        assert line.startswith("error: "), line
        return line[len("error: ") :]


@pytest.fixture
def run_sim(sim: Path, tmp_path: Path):
    """Runs `sim ARGS --out <fresh dir>` from the repository root."""
    counter = iter(range(1_000_000))

    def run(*args: str) -> SimRun:
        out = tmp_path / f"sim-out-{next(counter)}"
        proc = subprocess.run(
            [str(sim), *args, "--out", str(out)],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=600,
        )
        return SimRun(proc, out)

    return run


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test runs from the repository root, as the CLI runs above: relative scene
    paths then name the same files, and messages the same paths."""
    monkeypatch.chdir(REPO)


@pytest.fixture(scope="session")
def default_scene() -> grasplab.Scene:
    """scenes/default.toml: the box, planned from the camera, closed loop, σ = 3 mm."""
    return grasplab.Scene.load("scenes/default.toml")


def scene_copy(tmp_path: Path, name: str, edit=lambda text: text) -> Path:
    """A copy of scenes/<name>.toml in `tmp_path` with its asset paths made absolute
    (so it loads from anywhere) and `edit` applied to its text. The scene's `name` key is
    kept, so its trials draw the same errors as the original's."""
    text = (SCENES / f"{name}.toml").read_text(encoding="utf-8")
    text = text.replace('"../assets/', f'"{REPO}/assets/')
    path = tmp_path / f"{name}.toml"
    path.write_text(edit(text), encoding="utf-8")
    return path
