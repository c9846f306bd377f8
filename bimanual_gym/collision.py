"""Collision workarounds for MuJoCo 3.3 applied to a scene spec before compilation."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

BOX = mujoco.mjtGeom.mjGEOM_BOX
MESH = mujoco.mjtGeom.mjGEOM_MESH


def boxes_as_meshes(spec: mujoco.MjSpec) -> int:
    """Replace every colliding box geom by a convex mesh of the same shape; returns how many were replaced.

    MuJoCo's analytic box-box collider (``mjc_BoxBox``, MuJoCo <= 3.3) has two defects that our scenes hit all the
    time, since fingers, blocks, tables, walls and panels are all boxes: near edges and flush faces it returns phantom
    contacts as deep as a box's width (google-deepmind/mujoco#3476), e.g. a finger reported 79-163 mm inside a table,
    lid or door it is 1 mm away from, which the solver answers with a kick of several m/s; and it under-reports real
    depths by a factor of two (mujoco_warp#822, the same code), so a block pressed onto the table sinks twice as far as
    the contact softness implies. Mesh pairs take the general convex collider (GJK/EPA, with ``multiccd`` for the
    several points of a face contact), which has neither defect. Same shape, mass and friction; inertia from the mesh
    equals the box's.
    """
    meshes: dict[tuple[float, float, float], str] = {}
    replaced = 0
    for geom in spec.geoms:
        if geom.type != BOX or (geom.contype == 0 and geom.conaffinity == 0):
            continue
        size = tuple(float(s) for s in geom.size[:3])
        if size not in meshes:
            meshes[size] = f"box_mesh/{len(meshes)}"
            corners = np.array(list(itertools.product(*[(-s, s) for s in size])))
            spec.add_mesh(name=meshes[size], uservert=corners.ravel().tolist())
        geom.type = MESH
        geom.meshname = meshes[size]
        replaced += 1
    spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_MULTICCD
    return replaced
