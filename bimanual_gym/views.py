"""Numpy views of one ``MjData``'s arrays, looked up once instead of on every env step."""

from __future__ import annotations

import mujoco
import numpy as np


class DataViews:
    """The arrays of ``data`` named in :attr:`NAMES`, as attributes, and those in :attr:`FLAT` also flattened
    (``xpos_flat``, ...).

    Every attribute access on ``MjData`` builds a new array object (0.2-0.5 us); the per-step code of a mass-point
    task reads a dozen of them, against some 25 us of physics. Gathering rows and columns with one flat index array
    (``cvel_flat[index]``) is several times faster than mixed indexing (``cvel[bodies, 3:5]``) and gives the same
    values. The views are rebuilt after unpickling or deep-copying, where a stored view would arrive as a detached copy.

    :param data: the MuJoCo data to view
    """

    NAMES = ("qpos", "qvel", "ctrl", "xpos", "xquat", "cvel", "site_xpos", "mocap_pos", "mocap_quat")
    FLAT = ("xpos", "xquat", "cvel", "site_xpos")

    def __init__(self, data: mujoco.MjData) -> None:
        self.data = data
        self._bind()

    def _bind(self) -> None:
        for name in self.NAMES:
            setattr(self, name, getattr(self.data, name))
        for name in self.FLAT:
            setattr(self, f"{name}_flat", getattr(self, name).reshape(-1))  # a view: MjData arrays are contiguous

    def __getstate__(self) -> dict:
        return {"data": self.data}

    def __setstate__(self, state: dict) -> None:
        # Bind on first use, not here: unpickling may restore the MjData's contents (and buffers) after this call.
        self.data = state["data"]

    def __getattr__(self, name: str) -> np.ndarray:
        # Only reached for a missing attribute, i.e. before the first use after unpickling or copying.
        if name in self.NAMES or name.removesuffix("_flat") in self.FLAT:
            self._bind()
            return getattr(self, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


def flat_index(rows: np.ndarray, columns: np.ndarray | range, width: int) -> np.ndarray:
    """Indices ``(len(rows), len(columns))`` of the cells ``[rows][:, columns]`` of a flattened ``(n, width)`` array."""
    return np.asarray(rows, dtype=np.intp)[:, None] * width + np.asarray(columns, dtype=np.intp)
