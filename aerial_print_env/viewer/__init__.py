"""An interactive 3D view of plans, toolpaths, schedules and fleet prints, in a local web page (viser).

- :mod:`.recording`: what a fleet print records for the viewer (UAV poses and arms at
  ``env.record_hz``, written as ``poses.npz`` beside ``metrics.json``); imports numpy alone, so the
  simulator pays nothing for the viewer's library.
- :mod:`.run`: reading a run folder (plan, G-code, schedule, beads, poses) into plain arrays, with
  :class:`ViewerInputError` for a folder that holds nothing to show.
- :mod:`.scene`: the viser scene and its controls (layer and time sliders, bead picking).
- :mod:`.live`: the same view fed from a running simulator (``render_mode="human"``).

The stage sits above ``sim`` (it reads the simulator's files and state) and below ``envs`` (whose
``render_mode="human"`` uses it); viser is imported only when a view is opened (the ``viewer`` extra).
"""

from __future__ import annotations

from .recording import POSE_FILE, PoseRecorder, Poses, load_poses
from .run import RunData, ViewerInputError, load_run

__all__ = ["POSE_FILE", "PoseRecorder", "Poses", "RunData", "ViewerInputError", "load_poses", "load_run"]
