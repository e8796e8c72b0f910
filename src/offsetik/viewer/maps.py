"""Capability maps in the viewer: voxels coloured by reachability index, and their legend."""

from __future__ import annotations

import math

import numpy as np

from .style import _CAMERA_DIRECTION, ROOT, _hex, _translation

__all__ = ["map_colours"]

#: Boxes of the capability map's legend (values 0.1, 0.2, ..., 1.0).
MAP_LEGEND_BINS = 10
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
    # step back so the whole grid is in view (the orbit centre stays the world origin)
    g = cmap.grid
    corners = np.abs(np.stack([np.asarray(g.origin), np.asarray(g.origin) + g.voxel * (np.asarray(g.shape) - 1)]))
    radius = float(np.linalg.norm(corners.max(axis=0))) + g.voxel
    d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    viewer.set_camera(max(viewer._reach * float(np.linalg.norm(_CAMERA_DIRECTION)), 2.2 * radius) * d)
    if legend:
        _map_legend(viewer, node["legend"], cmap, column, top)
    return int(keep.sum())

def _map_legend(viewer, node, cmap, column: str, top: float) -> None:
    """Boxes of the colours of 0.1 … 1.0 stacked beside the grid, as tall as it, and (with
    matplotlib) a labelled colour bar facing the default camera."""
    import meshcat.geometry as mg

    g = cmap.grid
    height = max(g.shape[2] * g.voxel, 0.2)
    edge = height / MAP_LEGEND_BINS
    x = g.origin[0] + g.shape[0] * g.voxel + edge
    y = g.origin[1] + g.shape[1] * g.voxel
    z0 = g.origin[2] - 0.5 * g.voxel + 0.5 * edge
    for b in range(MAP_LEGEND_BINS):
        v = (b + 1) / MAP_LEGEND_BINS
        box = node[f"bin{b}"]
        box.set_object(mg.Box([edge, edge, edge]),
                       mg.MeshLambertMaterial(color=_hex(map_colours(np.array([v]))[0])))
        box.set_transform(_translation(x, y, z0 + b * edge))
    board = _legend_png(column, top)
    if board is not None:
        # a thin opaque box whose +z face (where three.js draws the texture upright) faces
        # the default camera, "up" along the world's z, just right of the boxes on screen
        phi = math.atan2(_CAMERA_DIRECTION[1], _CAMERA_DIRECTION[0])
        right = np.array([-math.sin(phi), math.cos(phi), 0.0])
        width = 0.6 * height
        T = np.eye(4)
        T[:3, 0] = right
        T[:3, 1] = (0.0, 0.0, 1.0)
        T[:3, 2] = (math.cos(phi), math.sin(phi), 0.0)
        T[:3, 3] = np.array([x, y, z0 - 0.5 * edge + 0.5 * height]) + (0.5 * width + edge) * right
        mat = mg.MeshBasicMaterial(map=mg.ImageTexture(image=mg.PngImage(board)))
        node["labels"].set_object(mg.Box([width, height, 1e-3]), mat)
        node["labels"].set_transform(T)

