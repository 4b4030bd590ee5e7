"""Terrain -> MuJoCo: build the FROG scene for a layout (MjSpec).

* ``mark`` mode: the ground stays a plane; each obstacle becomes a thin red box that does not
  collide (the paper's rubber mats). Touching one is detected by the simulation, not by contact.
* ``ditch`` mode: the ground plane is replaced by box tiles that cover a corridor around the
  course everywhere except the obstacles, over a pit floor ``DITCH_DEPTH`` below: a foot that
  steps into a hole really falls into it.

Compiled models are cached per (xml file, layout), so resetting onto the same layout is free.
"""

from __future__ import annotations

import functools
import itertools
import os
from pathlib import Path

import mujoco
import numpy as np

from frog_env.terrain import Layout

ASSETS_DIR = Path(__file__).resolve().parent / "assets"
DEFAULT_XML = "scene.xml"
MARK_HEIGHT = 0.001
"""Half-thickness (m) of the visual mark boxes."""
DITCH_DEPTH = 0.40
"""Depth (m) of the pit floor under the holes of ``ditch`` layouts."""
GROUND_THICKNESS = 0.05
"""Half-thickness (m) of the ground tiles of ``ditch`` layouts."""
CORRIDOR_MARGIN = (3.0, 4.0, 3.0)
"""Ground tiles extend this far behind the start, beyond the goal, and to each side (m)."""
MARK_RGBA = (0.85, 0.1, 0.1, 1.0)


def resolve_xml(xml_file: str | os.PathLike[str]) -> Path:
    """A bare file name is looked up in ``frog_env/assets``; a path is used as given.

    Raises ValueError naming the file when it does not exist.
    """
    if not isinstance(xml_file, str | os.PathLike):
        raise ValueError(f"xml_file={xml_file!r} must be a file name or path")
    path = Path(xml_file)
    if not path.is_absolute() and path.parent == Path(".") and not path.exists():
        path = ASSETS_DIR / path
    if not path.is_file():
        raise ValueError(f"xml_file={str(xml_file)!r} not found (looked at {path})")
    return path


def ground_tiles(
    holes: list[tuple[float, float, float, float]], bounds: tuple[float, float, float, float]
) -> list[tuple[float, float, float, float]]:
    """Cover the rectangle ``bounds`` minus the ``holes`` with disjoint rectangles.

    Rectangles are ``(x_min, x_max, y_min, y_max)``. The bounds are cut on a grid of all hole
    edges; free cells are merged along x within each y-strip.
    """
    x0, x1, y0, y1 = bounds
    xs = sorted({x0, x1} | {float(np.clip(v, x0, x1)) for h in holes for v in (h[0], h[1])})
    ys = sorted({y0, y1} | {float(np.clip(v, y0, y1)) for h in holes for v in (h[2], h[3])})
    tiles: list[tuple[float, float, float, float]] = []
    for ya, yb in itertools.pairwise(ys):
        ym = 0.5 * (ya + yb)
        run_start: float | None = None
        for xa, xb in itertools.pairwise(xs):
            xm = 0.5 * (xa + xb)
            free = not any(h[0] < xm < h[1] and h[2] < ym < h[3] for h in holes)
            if free and run_start is None:
                run_start = xa
            if not free and run_start is not None:
                tiles.append((run_start, xa, ya, yb))
                run_start = None
        if run_start is not None:
            tiles.append((run_start, xs[-1], ya, yb))
    return tiles


def _add_marks(spec: mujoco.MjSpec, layout: Layout) -> None:
    for k, ob in enumerate(layout.obstacles):
        spec.worldbody.add_geom(
            name=f"obstacle_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * (ob.x_max - ob.x_min), 0.5 * (ob.y_max - ob.y_min), MARK_HEIGHT],
            pos=[0.5 * (ob.x_min + ob.x_max), 0.5 * (ob.y_min + ob.y_max), MARK_HEIGHT],
            rgba=list(MARK_RGBA),
            contype=0,
            conaffinity=0,
        )


def _add_ditches(spec: mujoco.MjSpec, layout: Layout) -> None:
    floor = spec.geom("floor")
    friction = list(floor.friction)
    spec.delete(floor)
    back, ahead, side = CORRIDOR_MARGIN
    bounds = (-back, layout.goal_x + ahead, -side, side)
    holes = [(o.x_min, o.x_max, o.y_min, o.y_max) for o in layout.obstacles]
    spec.worldbody.add_geom(
        name="pit_floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        pos=[0, 0, -DITCH_DEPTH],
        rgba=[0.12, 0.06, 0.04, 1.0],
        friction=friction,
    )
    for k, (xa, xb, ya, yb) in enumerate(ground_tiles(holes, bounds)):
        spec.worldbody.add_geom(
            name=f"ground_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * (xb - xa), 0.5 * (yb - ya), GROUND_THICKNESS],
            pos=[0.5 * (xa + xb), 0.5 * (ya + yb), -GROUND_THICKNESS],
            material="ground",
            friction=friction,
        )
    # Mark the hole rims so the ditches read clearly in renders.
    for k, ob in enumerate(layout.obstacles):
        spec.worldbody.add_geom(
            name=f"obstacle_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * (ob.x_max - ob.x_min), 0.5 * (ob.y_max - ob.y_min), 0.002],
            pos=[0.5 * (ob.x_min + ob.x_max), 0.5 * (ob.y_min + ob.y_max), -0.25 * DITCH_DEPTH],
            rgba=[0.6, 0.1, 0.05, 0.35],
            contype=0,
            conaffinity=0,
        )


@functools.lru_cache(maxsize=16)
def _compile(xml_path: str, layout: Layout) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(xml_path)
    if layout.mode == "ditch":
        _add_ditches(spec, layout)
    else:
        _add_marks(spec, layout)
    return spec.compile()


def build_model(layout: Layout, xml_file: str | os.PathLike[str] = DEFAULT_XML) -> mujoco.MjModel:
    """Compile the scene for ``layout``. Returns a fresh copy (callers may change options)."""
    model = _compile(str(resolve_xml(xml_file)), layout)
    return copy_model(model)


def copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A deep copy of a compiled model."""
    import copy

    return copy.deepcopy(model)
