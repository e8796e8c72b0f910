"""Capability maps in the viewer: voxels coloured by reachability index, and their legend."""

from __future__ import annotations

import numpy as np

from .style import _CAMERA_DIRECTION, FRAME_DISTANCE, ROOT, _hex, _translation

__all__ = ["map_colours"]

#: Boxes of the capability map's legend (values 0.1, 0.2, ..., 1.0).
MAP_LEGEND_BINS = 10
#: The legend's gaps (between the grid and the boxes, the boxes and the labels), in box edges
MAP_LEGEND_GAP = 1.5
#: Width of the labelled colour bar, as a fraction of the legend's height
MAP_LEGEND_LABEL_WIDTH = 0.6
#: The camera's distance from a map's centre, in radii of the grid's bounding ball (at least
#: the arm's framing distance)
MAP_DISTANCE = 2.2
#: Drawn size of a map voxel, as a fraction of its edge (gaps let the eye see the layers).
MAP_POINT_SIZE = 0.5
#: viridis at 0, 0.05, ..., 1 (matplotlib's table), so that the map needs no matplotlib.
_VIRIDIS = np.array([
    (0.267004, 0.004874, 0.329415), (0.280267, 0.073417, 0.397163), (0.282623, 0.140926, 0.457517),
    (0.273006, 0.204520, 0.501721), (0.253935, 0.265254, 0.529983), (0.229739, 0.322361, 0.545706),
    (0.206756, 0.371758, 0.553117), (0.183898, 0.422383, 0.556944), (0.163625, 0.471133, 0.558148),
    (0.144759, 0.519093, 0.556572), (0.127568, 0.566949, 0.550556), (0.119423, 0.611141, 0.538982),
    (0.134692, 0.658636, 0.517649), (0.185783, 0.704891, 0.485273), (0.266941, 0.748751, 0.440573),
    (0.369214, 0.788888, 0.382914), (0.477504, 0.821444, 0.318195), (0.606045, 0.850733, 0.236712),
    (0.741388, 0.873449, 0.149561), (0.876168, 0.891125, 0.095250), (0.993248, 0.906157, 0.143936)])


def map_colours(values) -> np.ndarray:
    """RGB (N, 3) in 0 … 1 of ``values`` on 0 … 1 (viridis, linear between 21 stops)."""
    v = np.clip(np.asarray(values, dtype=float), 0.0, 1.0)
    grid = np.linspace(0.0, 1.0, _VIRIDIS.shape[0])
    return np.column_stack([np.interp(v, grid, _VIRIDIS[:, c]) for c in range(3)])



def _legend_png(column: str, top: float) -> bytes | None:
    """A small labelled colour bar (PNG bytes), or None without matplotlib."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.colorbar import ColorbarBase
        from matplotlib.colors import Normalize
        from matplotlib.figure import Figure
    except ImportError:
        return None
    import io

    import matplotlib

    fig = Figure(figsize=(1.2, 2.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.1, 0.05, 0.25, 0.9))
    ColorbarBase(ax, cmap=matplotlib.colormaps["viridis"], norm=Normalize(0.0, top),
                 label="reachability index" if column == "index" else column)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", facecolor="white")
    return buf.getvalue()



def show_map(viewer, cmap, column: str = "index", *, legend: bool = True) -> int:
    """:meth:`Viewer.show_map` (see there) drawing into ``viewer``."""
    import meshcat.geometry as mg

    values = cmap.column(column)
    top = 1.0 if column == "index" else max(float(values.max()), 1e-12)
    keep = cmap.voxel_done() & (values > 0)
    P = cmap.centres()[keep]
    node = viewer.vis[f"{ROOT}/map"]
    node.delete()
    colours = map_colours(values[keep] / top)
    node["voxels"].set_object(mg.PointCloud(P.T.astype(np.float32), colours.T.astype(np.float32),
                                            size=MAP_POINT_SIZE * float(cmap.grid.voxel)))
    node.set_transform(viewer._T_world_base)
    g = cmap.grid
    lo = np.asarray(g.origin) - 0.5 * g.voxel
    hi = np.asarray(g.origin) + g.voxel * (np.asarray(g.shape) - 0.5)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    corners = corners @ viewer._T_world_base[:3, :3].T + viewer._T_world_base[:3, 3]  # world
    centre = corners.mean(axis=0)
    radius = float(np.linalg.norm(corners - centre, axis=1).max())
    d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    distance = max(FRAME_DISTANCE * viewer._radius, MAP_DISTANCE * radius)
    height = float(np.ptp(corners[:, 2]))
    right = _right_of(d)
    # the camera looks a little right of the grid's centre, so that the legend beside it is
    # in view too
    target = centre + (0.5 * _legend_width(height) if legend else 0.0) * right
    viewer.set_camera(target + distance * d, target=target)
    if legend:
        _map_legend(viewer, node["legend"], corners, target + distance * d, target, column, top)
    return int(keep.sum())


def _right_of(d: np.ndarray) -> np.ndarray:
    """The screen's right, horizontal, for a camera along ``d`` (towards it) with z up."""
    right = np.cross(-d, (0.0, 0.0, 1.0))
    return right / np.linalg.norm(right)


def _legend_width(height: float) -> float:
    """Width (m) of the legend beside a grid ``height`` tall: gap, boxes, gap, labels."""
    edge = height / MAP_LEGEND_BINS
    return 2.0 * MAP_LEGEND_GAP * edge + edge + MAP_LEGEND_LABEL_WIDTH * height


def _map_legend(viewer, node, corners, camera, target, column: str, top: float) -> None:
    """The legend beside the grid (its corners ``corners``, world frame) as the camera at
    ``camera`` looking at ``target`` sees it: a column of boxes of the colours of 0.1 … 1.0, as
    tall as the grid, right of every point of the grid on the screen, and (with matplotlib) a
    labelled colour bar right of the boxes, facing the camera."""
    import meshcat.geometry as mg

    node.set_transform(np.linalg.inv(viewer._T_world_base))  # the legend is placed in the world frame
    f = (target - camera) / np.linalg.norm(target - camera)
    right = _right_of(-f)
    height = max(float(np.ptp(corners[:, 2])), 0.2)
    edge = height / MAP_LEGEND_BINS
    depth = float(np.linalg.norm(target - camera))
    # the grid's rightmost point on the screen (a slope: lateral offset / depth) and the plane
    # through the target facing the camera, where the legend stands
    v = corners - camera
    slope = float(((v @ right) / (v @ f)).max())
    # the boxes' left side, from the target; the gap (more than an edge) keeps a box's
    # corners right of the grid on the screen however the box is seen
    lateral = slope * depth + MAP_LEGEND_GAP * edge
    bottom = float(corners[:, 2].min())
    base = target + (lateral + 0.5 * edge) * right
    base[2] = bottom
    for b in range(MAP_LEGEND_BINS):
        value = (b + 1) / MAP_LEGEND_BINS
        box = node[f"bin{b}"]
        box.set_object(mg.Box([edge, edge, edge]),
                       mg.MeshLambertMaterial(color=_hex(map_colours(np.array([value]))[0])))
        at = base + (b + 0.5) * edge * np.array([0.0, 0.0, 1.0])
        box.set_transform(_translation(*at))
    board = _legend_png(column, top)
    if board is not None:
        # a thin opaque box whose +z face (where three.js draws the texture upright) faces
        # the camera horizontally, "up" along the world's z, right of the boxes
        width = MAP_LEGEND_LABEL_WIDTH * height
        facing = np.array([-f[0], -f[1], 0.0]) / np.linalg.norm(f[:2])
        T = np.eye(4)
        T[:3, 0] = np.cross((0.0, 0.0, 1.0), facing)
        T[:3, 1] = (0.0, 0.0, 1.0)
        T[:3, 2] = facing
        T[:3, 3] = target + (lateral + edge + MAP_LEGEND_GAP * edge + 0.5 * width) * right
        T[2, 3] = bottom + 0.5 * height
        mat = mg.MeshBasicMaterial(map=mg.ImageTexture(image=mg.PngImage(board)))
        node["labels"].set_object(mg.Box([width, height, 1e-3]), mat)
        node["labels"].set_transform(T)
