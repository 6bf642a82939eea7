"""Top-view geometry of the free-swimming VCUUV in earth axes, for pictures (``tools/vcuuv_swim_plots.py``).

The hull's planform is its section width κ s(d) either side of the centre line (:class:`.hull.HullProfile`);
the tail's body continues along the tail's stations to the peduncle, the links are drawn at their joint
angles (:func:`.rigid.link_points`), the caudal fin as its chord (its span is vertical). Earth axes x north,
y east; a picture puts east to the right and north up.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .hull import HullModel, HullProfile
from .rigid import link_points

FloatArray = NDArray[np.float64]


class Outline(NamedTuple):
    """Earth-frame polylines (n, 2) in (north, east): the hull's closed planform, the tail body's (joint 1 to
    the peduncle, joint 4), and the tail's centre line (joints 1..4 and the trailing edge: the fin is its chord)."""

    hull: FloatArray
    body: FloatArray
    tail: FloatArray


def body_to_earth(points: ArrayLike, pose: ArrayLike) -> FloatArray:
    """Body points (x forward, y starboard) to earth (north, east) at pose (x, y, ψ)."""
    p = np.asarray(points, dtype=float)
    x, y, psi = (float(v) for v in pose)  # type: ignore[union-attr]
    c, s = math.cos(psi), math.sin(psi)
    return np.column_stack((x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]))


class VehicleDrawing:
    """Outlines of one vehicle (hull model and tail parameters) at any pose and tail shape."""

    def __init__(self, hull: HullModel, samples: int = 60) -> None:
        self.hull = hull
        profile = HullProfile(hull.params, hull.tail)
        d = np.linspace(0.0, profile.bridge, samples)
        half = 0.5 * float(hull.params.width_ratio) * profile.depth(d)  # type: ignore[arg-type]
        x = hull.origin - d
        self._planform = np.vstack((np.column_stack((x, half)), np.column_stack((x[::-1], -half[::-1]))))
        self._planform = np.vstack((self._planform, self._planform[:1]))

    def outline(self, pose: ArrayLike, q: ArrayLike) -> Outline:
        """The hull's planform, the tail body's and the tail's centre line at ``pose`` with joint angles ``q``."""
        tail = self.hull.tail
        pts = link_points(q, tail)  # tail frame: x aft of joint 1, y starboard
        centre = np.column_stack((self.hull.bridge_x - pts[:, 0], pts[:, 1]))
        # the body's half-width κ s/2 at joints 1..4, normal to the mean direction of the links meeting there
        theta = np.cumsum(np.asarray(q, dtype=float))
        direction = np.concatenate(([0.0], theta))  # the hull's axis ahead of joint 1
        mean = 0.5 * (direction[:-1] + direction[1:])
        half = 0.5 * float(self.hull.params.width_ratio) * np.asarray(tail.section_depths[:4])  # type: ignore[arg-type]
        normal = np.column_stack((np.sin(mean), np.cos(mean)))  # tail frame (x aft, y) → body: x reversed
        side = centre[:4] + half[:, None] * normal
        other = centre[:4] - half[:, None] * normal
        body = np.vstack((side, other[::-1], side[:1]))
        return Outline(body_to_earth(self._planform, pose), body_to_earth(body, pose), body_to_earth(centre, pose))
