"""offsetik's tuning constants, in one place, with units.

The numeric ones the compiled kernel uses are defined once, in
``src/kernel/include/offsetik/config.hpp``, and read here from the compiled module
(``offsetik._core.constants()``); the rest belong to the Python layer (input checks).

The kernel's constants are listed below, each with its description (units first), as
``offsetik._core.constant_docs()`` gives them.
"""

from __future__ import annotations

from . import _core

#: Poses checked per NumPy call in the pose check of the batch entry points (solver.check_poses):
#: a million at once holds the interpreter for seconds, so Ctrl-C would wait (poses).
CHECK_CHUNK = 1 << 15
#: Every kernel constant by name.
KERNEL: dict = dict(_core.constants())
globals().update(KERNEL)
#: Their descriptions (units first), from config.hpp.
KERNEL_DOCS: dict = dict(_core.constant_docs())
if __doc__ is not None:  # python -OO drops docstrings
    __doc__ += "\nKernel constants\n----------------\n" + "\n".join(
        f"{name} = {KERNEL[name]!r}\n    {KERNEL_DOCS[name]}" for name in KERNEL) + "\n"

#: Between ORTHO_TOL and this, the rotation is re-orthonormalised with a warning; above, rejected.
ORTHO_REPAIR_TOL = 1e-4
#: Path builders' arguments and pose files: a rotation up to this far from orthonormal
#: (max |RᵀR − I|) or a quaternion this far from unit norm is normalised (files write few
#: digits); beyond, rejected.
NORMALIZE_TOL = 1e-3
#: Scene obstacles' poses: the largest max |RᵀR − I| accepted (the rotation is used as given).
SCENE_ORTHO_TOL = 1e-6

#: Largest ``max_iter`` accepted (Newton iterations per start; the default is 30, and an
#: ``ik_all`` at this bound takes about half a second).
MAX_ITER = 10_000
#: Largest ``tol`` accepted, metres + radians (a looser tolerance accepts wrong poses).
MAX_TOL = 1.0
#: Largest number of workers (threads) accepted by the batch functions.
MAX_WORKERS = 1024
#: Largest number of points a path builder (``offsetik.paths``) makes, and ``track`` solves.
MAX_POINTS = 1_000_000

#: Scene files (:meth:`offsetik.Scene.load`): the largest file read, bytes.
SCENE_MAX_BYTES = 64 * 2**20
#: ... the most YAML nodes that aliases may add by repetition (``*anchor``), beyond the
#: document's own: a scene that reuses a size or a pose stays far below; an alias "bomb"
#: (nested aliases, a few hundred bytes expanding to billions of nodes) is refused at once.
SCENE_MAX_ALIAS_NODES = 100_000
#: ... the largest position coordinate and size accepted, metres (as ``offsetik.urdf``'s
#: MAX_LENGTH: beyond, a units or export bug).
SCENE_MAX_LENGTH = 1e4
#: ... the largest rpy angle accepted, radians (as ``offsetik.urdf``'s MAX_ANGLE).
SCENE_MAX_ANGLE = 1e3
#: Characters of an offending value quoted in an error message (longer ones are abridged).
MESSAGE_VALUE_CHARS = 200

# ---- timed trajectories (offsetik.timing)
#: Default control period of a timed trajectory, seconds.
TIMING_DT = 0.008
#: Default acceleration limit of a joint: its velocity limit reached in this many seconds
#: (a_max = v_max / TIMING_ACCELERATION_TIME, rad/s²), when neither ``acceleration=`` nor a
#: joint_limits YAML gives one.
TIMING_ACCELERATION_TIME = 0.5
#: Time-optimal grid: at least this many grid points per stretch of path between two stops.
TIMING_GRID_MIN = 100
#: Time-optimal grid: spacing h where 0.5·|q''(s)|·h² stays below this (rad), as toppra's
#: propose_gridpoints measures it.
TIMING_GRID_ERROR = 1e-5
#: Time-optimal grid: at most this many grid points per stretch.
TIMING_GRID_MAX = 5000
#: A corner of the Cartesian path (the arm stops there): consecutive steps whose directions
#: (translation in m, rotation in rad, as one 6-vector) turn by more than this (rad).
TIMING_CORNER_ANGLE = 0.35
#: Where the FK of the joint spline's midpoint between two path points is farther than this
#: (m) from the Cartesian path, the midpoint's pose is solved and added (at most
#: TIMING_REFINE_ROUNDS halvings).
TIMING_PATH_TOL = 1e-7
#: After that refinement, a stretch whose joint spline still strays farther than this (m)
#: from the Cartesian path is refused (its solutions fold near a singularity), naming the point.
TIMING_REFUSE_TOL = 10 * TIMING_PATH_TOL
TIMING_REFINE_ROUNDS = 4
#: Consecutive path points whose joints differ by less than this (rad) are one point.
TIMING_SAME_POINT = 1e-9

__all__ = sorted([*KERNEL, "CHECK_CHUNK", "KERNEL", "KERNEL_DOCS", "MAX_ITER", "MAX_POINTS", "MAX_TOL", "MAX_WORKERS",
                  "MESSAGE_VALUE_CHARS", "NORMALIZE_TOL", "ORTHO_REPAIR_TOL", "ORTHO_TOL",
                  "SCENE_MAX_ALIAS_NODES", "SCENE_MAX_ANGLE", "SCENE_MAX_BYTES", "SCENE_MAX_LENGTH",
                  "SCENE_ORTHO_TOL", "TIMING_ACCELERATION_TIME",
                  "TIMING_CORNER_ANGLE", "TIMING_DT", "TIMING_GRID_ERROR", "TIMING_GRID_MAX",
                  "TIMING_GRID_MIN", "TIMING_PATH_TOL", "TIMING_REFINE_ROUNDS", "TIMING_REFUSE_TOL",
                  "TIMING_SAME_POINT"])
