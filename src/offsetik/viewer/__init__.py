"""Show an arm, target poses, IK solutions and solved trajectories in the browser (meshcat).

The scene is drawn by Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` from the
URDF's visual geometry (meshes or primitives), reduced the same way as the :class:`~offsetik.Arm`
(locked joints folded in).  A meshcat server runs in a subprocess; the page it serves shows
the scene and its animation controls (Open Controls → Animations: play, pause, time scrubber).

::

    import offsetik
    from offsetik.viewer import Viewer

    viewer = Viewer(offsetik.load("hsr_br606"))   # starts a meshcat server
    print(viewer.url)                             # open it in a browser
    viewer.show([0.3, 1.2, -0.5, 0.0, 0.8, 0.0])

Scene layout (paths under meshcat's ``/meshcat`` root):

``offsetik/robot/visuals/<geometry>``
    the arm (one node per URDF visual, plus ``skeleton_*`` nodes when the skeleton is drawn)
``offsetik/targets/<name>``
    target poses, as red/green/blue axes triads
``offsetik/trajectory/{planned,achieved,failed,tool}``
    the target path (a line), the tool points reached (FK of the solved q), the samples that
    failed, and a triad that follows the tool in the animation
``offsetik/solutions/<k>``
    side-by-side robot instances of :meth:`Viewer.show_solutions`

Nothing here imports meshcat until a :class:`Viewer` (or :func:`start_server`) is created, and
a missing meshcat raises :class:`~offsetik.errors.MissingDependencyError` naming the package.
Meshes that cannot be found are left out with a :class:`MeshNotFoundWarning` naming them, and
the arm is also drawn as a kinematic skeleton (cylinders between the joint origins), so a
URDF without its mesh package still shows something that moves correctly.

The package's modules, one concept each: :mod:`~offsetik.viewer.server` (the meshcat server
subprocess and the window that talks to it), :mod:`~offsetik.viewer.meshes` (the arm's visual
geometry: meshes found and made drawable, the skeleton), :mod:`~offsetik.viewer.core` (the
:class:`Viewer`: the arm, targets, obstacles, solutions, the camera),
:mod:`~offsetik.viewer.trajectories` (paths, animation, playback of timed trajectories),
:mod:`~offsetik.viewer.maps` (capability maps and their legend) and
:mod:`~offsetik.viewer.style` (colours and sizes).
"""

from __future__ import annotations

from ..errors import ViewerError
from .core import Viewer, view_trajectory
from .maps import MAP_LEGEND_BINS, MAP_POINT_SIZE, map_colours
from .meshes import (MeshNotFoundWarning, _build_visuals, _package_roots, collada_for_meshcat,
                     missing_mesh_hint)
from .server import (ExposedServerWarning, MeshcatServer, _make_window, request_web_url,
                     _scene_commands, start_server)
from .style import ROOT
from .trajectories import CLOCK_STEP, PLAY_FRAME, SEVEN_SEGMENTS, load_trajectory

__all__ = [
    "ExposedServerWarning",
    "MeshNotFoundWarning",
    "MeshcatServer",
    "Viewer",
    "load_trajectory",
    "start_server",
    "view_trajectory",
]
