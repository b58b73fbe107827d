"""Type stubs of the compiled module ``grasplab._grasplab`` (re-exported by ``grasplab``).

The dicts ``observe_trial`` returns and ``errors=`` takes are described in
``grasplab.types``. The trial and grasp-map dicts are typed ``dict[str, Any]``: their full
structure is the JSON Schema in the repository's ``schemas/`` (``results.schema.json``,
the ``trials`` items; ``grasp_map.schema.json``).
"""

import os
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

from grasplab.types import ErrorOverrides, LoopMode, Observation

__all__ = [
    "RESULTS_SCHEMA",
    "GrasplabError",
    "Journal",
    "PlanError",
    "RecordError",
    "RenderError",
    "Run",
    "Scene",
    "SceneError",
    "TrialError",
    "__version__",
    "finish",
]

__version__: str
"""The package version (the ``grasplab-py`` crate's)."""

RESULTS_SCHEMA: str
"""The schema identifier ``results.json`` files carry, e.g. ``"grasplab.results/4"``."""

class GrasplabError(Exception):
    """The base of every error grasplab raises (Python argument errors are ``ValueError``
    / ``TypeError``)."""

class SceneError(GrasplabError):
    """A scene or asset file that cannot become a scene. The message names the file and
    the dotted key exactly as ``sim`` prints them."""

    kind: Literal["io", "parse", "invalid", "polygon"]
    """Unreadable file; invalid TOML or unknown/missing key; value out of range; invalid
    object polygon."""
    path: str
    """The file at fault (the scene, or an asset it names)."""
    key: str | None
    """The dotted key (``"invalid"`` and ``"polygon"``)."""
    line: int | None
    """1-based line (``"parse"``, when the parser gives one)."""
    column: int | None
    """1-based column (``"parse"``, when the parser gives one)."""

class TrialError(GrasplabError):
    """A trial that could not run at all (a grasp that fails is a result, not an error)."""

    scene: str
    """The scene file."""
    stage: Literal["pipeline", "closed_loop"]
    """The camera pipeline (render, vision, plan), or setting up the tactile correction."""

class PlanError(GrasplabError):
    """Planning the grasp map failed (camera pipeline or planner)."""

class RenderError(GrasplabError):
    """The camera frame could not be rendered."""

class RecordError(GrasplabError):
    """A rerun recording could not be written."""

@final
class Scene:
    """A scene loaded and validated from its TOML file (with its object and hand assets).

    Immutable and thread-safe: every method releases the GIL while it computes, so
    threads can run trials of one scene in parallel. Pickles as a reload of its path.
    """

    @staticmethod
    def load(path: str | os.PathLike[str]) -> Scene:
        """Loads and validates the scene file at ``path`` as ``sim`` does.

        Raises ``SceneError`` naming the file, the dotted key, the value and the accepted
        range, exactly as ``sim`` prints it (without its ``error:`` prefix).
        """

    @property
    def name(self) -> str:
        """The scene's name (its ``name`` key, else the file stem)."""
    @property
    def path(self) -> str:
        """The scene file's path as given to ``load``."""
    @property
    def seed(self) -> int:
        """The scene's own seed: what the methods use without one."""
    @property
    def group(self) -> str | None:
        """The scene's ``group`` key, or None."""
    @property
    def loop_mode(self) -> LoopMode:
        """The scene's own loop mode (``[closed_loop] enabled``)."""
    @property
    def object(self) -> str:
        """The object asset's name."""
    @property
    def has_grasp(self) -> bool:
        """Whether the scene gives its own grasp (``[grasp]``)."""
    @property
    def object_notes(self) -> list[str]:
        """What loading the object changed (holes ignored, collider simplified)."""
    @property
    def errors(self) -> ErrorOverrides:
        """The scene's ``[errors]`` σ, mm and degrees (every key present)."""

    def run_trial(
        self,
        seed: int | None = None,
        loop: LoopMode | None = None,
        errors: ErrorOverrides | dict[str, float] | None = None,
        record: str | os.PathLike[str] | None = None,
        record_every: int = 5,
    ) -> dict[str, Any]:
        """Runs one trial and returns its ``results.json`` entry, exactly as ``sim``
        writes it for this scene and seed.

        ``seed`` and ``loop`` default to the scene's; ``errors`` overrides the scene's
        ``[errors]`` σ; ``record`` writes the trial's rerun recording there (``.rrd``,
        every ``record_every``-th physics step), with the same result. Releases the GIL
        while the trial runs. Raises ``TrialError`` when the trial cannot run,
        ``RecordError`` when the recording cannot be written, ``ValueError`` /
        ``TypeError`` on bad arguments.
        """

    def observe_trial(
        self,
        seed: int | None = None,
        loop: LoopMode | None = None,
        errors: ErrorOverrides | dict[str, float] | None = None,
    ) -> Observation:
        """Runs one trial watched by the tactile pads and the closed loop's matcher: the
        trial's entry (as ``run_trial``), every tactile frame and every match, as numpy
        arrays. Releases the GIL while the trial runs."""

    def plan(self, true_polygon: bool = False, seed: int | None = None) -> dict[str, Any]:
        """The grasp map as ``sim --plan-only`` writes ``grasp_map.json``: from the camera
        frame of ``seed`` (default: the scene's), or on the object's true polygon. Raises
        ``PlanError``. Releases the GIL while it plans."""

    def render(self, seed: int | None = None) -> npt.NDArray[np.uint8]:
        """The scene camera's frame, ``(height, width)`` uint8 grey: the object at its
        scene pose before the hand moves, with the sensor noise of ``seed`` (default: the
        scene's), as ``sim --plan-only --frame`` writes it. Raises ``RenderError``."""

    def __reduce__(self) -> tuple[Any, tuple[str | os.PathLike[str]]]: ...


@final
class Run:
    """The jobs of a batch or σ sweep, numbered as ``sim SCENES --trials N [--loop MODE]
    [--seed S] [--sweep σ,...]`` numbers them (per σ, per scene, per loop mode, per seed):
    job ``i`` is the same trial wherever it runs."""

    def __init__(
        self,
        scenes: list[str | os.PathLike[str]],
        *,
        trials: int = 1,
        seed: int | None = None,
        loop: Literal["open", "closed", "both"] | None = None,
        sweep_mm: list[float] | None = None,
    ) -> None:
        """Loads the scenes (``SceneError`` on a bad file) and numbers the jobs; ``loop``
        None runs each scene's own mode (a sweep runs both); ``sweep_mm`` None is a batch.
        ``ValueError`` for the limits ``sim`` enforces (trials 1..10000, σ in [0, 50] mm,
        distinct, at most 64; scene names unique)."""

    def __len__(self) -> int:
        """The number of jobs."""

    @property
    def shape(self) -> dict[str, Any]:
        """The run as its journal's header holds it: scenes (name, path, group, seed,
        modes, model digest), trials, seed, σ values."""

    def run_jobs(self, jobs: list[int]) -> list[str]:
        """Runs the jobs (indices below ``len(run)``) in order, GIL released: their
        journal lines (JSON with the newline). A trial that cannot run is a line with its
        error, as in ``sim``'s batches."""

    def open_journal(
        self, out: str | os.PathLike[str], *, shard: str | None = None, resume: bool = False
    ) -> Journal:
        """Opens the run's journal in ``out`` (created if needed), as ``sim ... --out out
        [--shard K/N] [--resume]``: with ``resume`` a journal of the same run continues
        (``GrasplabError`` naming the difference if it is of another run)."""

    def finish(self, out: str | os.PathLike[str]) -> dict[str, Any]:
        """Writes the final files into ``out`` from the journals there: ``sim``'s files for
        the same run, byte for byte. Returns what ``finish`` returns."""

@final
class Journal:
    """A run's journal, open for appending."""

    @property
    def pending(self) -> list[int]:
        """The jobs (of this shard) not yet in the journal, in order."""

    @property
    def done(self) -> int:
        """How many jobs it held when opened."""

    @property
    def path(self) -> str:
        """The journal file."""

    def append(self, line: str) -> int:
        """Appends one line from ``Run.run_jobs`` (flushed at once); returns its job.
        ``ValueError`` for a line that is not a journal line of this run."""

def finish(out: str | os.PathLike[str], dirs: list[str | os.PathLike[str]]) -> dict[str, Any]:
    """Writes the final files of the run whose journals (``journal*.jsonl``) are in
    ``dirs`` into ``out``, as ``sim merge out DIR...``: ``{"kind": "batch", "reports":
    [{"label", "summary", "json", "csv", "object_notes"}]}`` or ``{"kind": "sweep",
    "title", "summaries", "files"}``. ``GrasplabError`` when a job is missing or the
    journals are of different runs."""
