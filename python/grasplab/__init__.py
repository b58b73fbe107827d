"""grasplab: a physics-simulated grasping testbed, from Python.

A three-fingered planar hand grasps polygon objects in a rapier2d world: the camera
frame is rendered, vision extracts the object's features, the planner picks a grasp,
the fingers approach with this trial's positioning errors, touch, correct by matching
each tactile frame against the camera's view (closed loop), squeeze, lift, and
disturbances decide physically whether the grasp holds.

This package wraps the Rust library the ``sim`` CLI is built on: the same validation,
the same trials, the same JSON. ::

    import grasplab

    scene = grasplab.Scene.load("scenes/default.toml")
    trial = scene.run_trial(seed=1)          # == results.json["trials"][0] of
    trial["hold"]["cause"]                   #    `sim scenes/default.toml --seed 1`
    grasp_map = scene.plan()                 # == grasp_map.json of `sim --plan-only`
    frame = scene.render()                   # numpy uint8, height x width
    seen = scene.observe_trial(seed=1)       # result + tactile frames + matches (numpy)

Many trials: ``Run`` numbers the jobs of a batch or sweep as ``sim`` does, ``Run.run_jobs``
runs some of them (anywhere) into journal lines, ``Journal.append`` keeps them, and
``finish`` writes the files ``sim`` writes. ``grasplab.ray.sweep`` does all of it on Ray
(``pip install ray``; not needed otherwise).

Every call that computes releases the GIL, so threads run trials in parallel.
Errors are ``GrasplabError`` subclasses whose messages are ``sim``'s one-line reasons.
"""

from ._grasplab import (
    RESULTS_SCHEMA,
    GrasplabError,
    Journal,
    PlanError,
    RecordError,
    RenderError,
    Run,
    Scene,
    SceneError,
    TrialError,
    __version__,
    finish,
)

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
