"""The interactive 3-D viewer in the browser (extra ``beekin[view]``, on viser).

- :class:`Viewer` -- an arm, its floor, a draggable target solved live, a GUI panel (app.py)
- :class:`ViewerState` -- what the viewer shows (joint vector, target, last result)
- :class:`GoalsViewer` -- ``Viewer(model, goals=[...])``: a gizmo per goal, every goal solved live
  (goals_view.py); :class:`GoalsViewerState` -- its joint vector, targets and each goal's report
- :func:`read_joint_path` -- the joint path of a `beekin solve-path` table, for playback
"""

from .app import ARM_COLOUR, Viewer, ViewerState, read_joint_path
from .goals_view import GoalsViewer, GoalsViewerState

__all__ = ["Viewer", "ViewerState", "GoalsViewer", "GoalsViewerState", "read_joint_path", "ARM_COLOUR"]
