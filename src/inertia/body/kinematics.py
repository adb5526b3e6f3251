"""Forward kinematics g^FK (thesis eqs. 5.3-5.5) and the pose/shape split (eqs. 5.6-5.11), vectorised.

Shapes: time first. Orientations are ``(n_frames, n_segments, 4)`` segment-to-world quaternions ``[w, x, y, z]``
(``docs/conventions.md``); positions ``(n_frames, n_segments, 3)`` in m, world Z up.

- :func:`forward_kinematics`: from *global* segment orientations and a skeleton to segment-origin positions.
  With global orientations known, each segment's origin is its parent's origin plus the parent's orientation
  applied to its offset: one batched rotation of all offsets, then a sum down the tree one depth level at a time
  (vectorised over frames and the segments of a level; time and memory linear in frames x segments).
- :func:`local_to_global` / :func:`global_to_local`: joint-local rotations (BVH channels) <-> segment-to-world
  orientations (a loop over the tree's depth levels, vectorised over frames and all segments of a level).
- :func:`split_pose` / :func:`join_pose`: absolute orientation ``q~`` of a reference segment (pelvis by default) and
  the relative orientations ``q^{i,~} = q~^-1 ⊗ q^i`` of the others (eq. 5.6-5.8), and back (``q^i = q~ ⊗ q^{i,~}``).
- :func:`pose_positions`: g^FK as the thesis uses it, the reference segment at the origin (eq. 5.4-5.5 remark).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.body.skeleton import Skeleton
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = [
    "Y_UP_TO_Z_UP_QUAT",
    "PoseShape",
    "euler_to_quat",
    "forward_kinematics",
    "global_to_local",
    "join_pose",
    "local_to_global",
    "pose_positions",
    "quat_to_euler",
    "split_pose",
]

Y_UP_TO_Z_UP_QUAT = rot.from_axis_angle(np.array([1.0, 0.0, 0.0]), np.pi / 2)
"""+90 deg about x: the rotation taking the BVH (Y up) world onto the project's Z-up world."""

_AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


def euler_to_quat(angles: ArrayLike, order: str, *, degrees: bool = True) -> NDArray[np.float64]:
    """Compose elementary rotations in the listed ``order`` (e.g. ``"zxy"``), intrinsic: ``R = R_z · R_x · R_y``.

    This is the BVH rule (channels compose in file order, each about the already-rotated axes). ``angles`` has
    shape ``(..., len(order))``, in **degrees** by default (the BVH file's unit; ``degrees=False`` for rad);
    returns ``(..., 4)`` ``[w, x, y, z]`` (joint-local frame -> parent frame). NaN angles give NaN quaternions.
    Not the project's yaw-pitch-roll (:func:`inertia.core.rotations.to_ypr`) unless ``order="zyx"`` in rad.
    """
    a = np.asarray(angles, dtype=np.float64)
    order = order.lower()
    if a.shape[-1:] != (len(order),) or any(c not in _AXES for c in order):
        raise ValidationError(f"angles (..., {len(order)}) and an order of x/y/z expected, got {a.shape}, {order!r}")
    if degrees:
        a = np.deg2rad(a)
    q = rot.identity(a.shape[:-1])
    with np.errstate(invalid="ignore"):  # inf angles -> NaN quaternions, as documented
        for k, c in enumerate(order):
            half = 0.5 * a[..., k]
            e = np.zeros((*a.shape[:-1], 4))
            e[..., 0] = np.cos(half)
            e[..., 1 + "xyz".index(c)] = np.sin(half)
            q = rot.multiply(q, e)
    return q


def quat_to_euler(q: ArrayLike, order: str, *, degrees: bool = True) -> NDArray[np.float64]:
    """Inverse of :func:`euler_to_quat` for a 3-axis ``order`` (scipy's intrinsic decomposition).

    Returns ``(..., 3)`` angles in **degrees** by default (for writing BVH; ``degrees=False`` for rad): the first
    and last in ``[-180, 180]``, the middle in ``[-90, 90]``."""
    order = order.lower()
    if len(order) != 3 or len(set(order)) != 3:
        raise ValidationError(f"quat_to_euler needs three distinct axes, got {order!r}")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: the composed rotation is still exact
        return rot._via_scipy(np.asarray(q, dtype=float), lambda r: r.as_euler(order.upper(), degrees=degrees),
                              (3,))


def _check_orient(skeleton: Skeleton, q: ArrayLike, name: str = "orientations") -> NDArray[np.float64]:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 2:
        q = q[None]
    if q.ndim != 3 or q.shape[1:] != (skeleton.n_segments, 4):
        raise ValidationError(f"{name} must have shape (n_frames, {skeleton.n_segments}, 4), got {q.shape}")
    return q


def local_to_global(skeleton: Skeleton, local: ArrayLike) -> NDArray[np.float64]:
    """Chain joint-local rotations (each segment relative to its parent; the root's relative to the world) into
    segment-to-world orientations: ``q_i = q_parent(i) ⊗ local_i``. Shapes ``(n_frames, n_segments, 4)``."""
    loc = _check_orient(skeleton, local, "local")
    out = np.empty_like(loc)
    out[:, 0] = loc[:, 0]
    par = skeleton.parents
    for idx in skeleton.levels[1:]:
        out[:, idx] = rot.multiply(out[:, par[idx]], loc[:, idx])
    return out


def global_to_local(skeleton: Skeleton, orientations: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`local_to_global`: ``local_i = q_parent(i)⁻¹ ⊗ q_i`` (root unchanged)."""
    q = _check_orient(skeleton, orientations)
    out = q.copy()
    out[:, 1:] = rot.multiply(rot.inverse(q[:, skeleton.parents[1:]]), q[:, 1:])
    return out


def forward_kinematics(
    skeleton: Skeleton,
    orientations: ArrayLike,
    origin: ArrayLike | None = None,
    *,
    anchor: str | int | None = None,
    translations: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """g^FK: segment-origin positions (m, world Z up) from segment-to-world orientations.

    Parameters
    ----------
    skeleton : the tree and rest offsets.
    orientations : ``(n_frames, n_segments, 4)`` segment-to-world quaternions (a single pose ``(n_segments, 4)``
        is taken as one frame).
    origin : world position of the ``anchor`` segment, ``(3,)`` or ``(n_frames, 3)``, m; default ``0``
        (the thesis's convention: the reference segment at the origin).
    anchor : segment placed at ``origin`` (name, body-model alias or index); default the root. Any segment may
        anchor: the others follow through the tree in both directions.
    translations : optional per-frame local translations ``(n_frames, n_segments, 3)`` m, in each parent's frame,
        replacing ``skeleton.offsets`` (BVH joints with position channels, whose translation varies per frame);
        NaN entries make that segment's subtree NaN (never filled). The root's entry is ignored (use ``origin``).

    Returns
    -------
    ``(n_frames, n_segments, 3)`` positions. NaN orientations give NaN positions downstream of them.
    """
    q = _check_orient(skeleton, orientations)
    n_f = q.shape[0]
    par = skeleton.parents
    if translations is None:
        t = np.broadcast_to(skeleton.offsets[1:], (n_f, skeleton.n_segments - 1, 3))
    else:
        tr = np.asarray(translations, dtype=np.float64)
        if tr.shape != (n_f, skeleton.n_segments, 3):
            raise ValidationError(f"translations must have shape ({n_f}, {skeleton.n_segments}, 3), got {tr.shape}")
        t = tr[:, 1:]
    rel = np.zeros((n_f, skeleton.n_segments, 3))
    rel[:, 1:] = rot.rotate(q[:, par[1:]], t)  # each bone in the world frame
    bad = ~np.isfinite(rel).all(axis=2)
    if bad.any():  # a non-finite bone makes its whole position NaN, then its subtree's (never filled)
        rel[bad] = np.nan
    for idx in skeleton.levels[2:]:  # level 1 hangs on the root (at 0); parents are summed before children
        rel[:, idx] += rel[:, par[idx]]
    if anchor is not None:
        a = skeleton.index(anchor)
        if a != 0:
            rel = rel - rel[:, a : a + 1]
    if origin is not None:
        o = np.asarray(origin, dtype=np.float64)
        if o.shape not in ((3,), (n_f, 3)):
            raise ValidationError(f"origin must have shape (3,) or ({n_f}, 3), got {o.shape}")
        rel = rel + (o if o.ndim == 1 else o[:, None, :])
    return rel


@dataclass(frozen=True, eq=False)
class PoseShape(ResultMixin):
    """A pose split as in thesis eq. 5.8: ``{[q~], [p^{O,~}]}``.

    Attributes
    ----------
    reference : index of the reference segment ``i_1`` in the skeleton (pelvis by default).
    absolute : ``(n_frames, 4)``, the reference segment's segment-to-world orientation ``q~``.
    shape : ``(n_frames, n_segments - 1, 4)``, the relative orientations ``q^{i,~} = q~⁻¹ ⊗ q^i`` of all other
        segments in skeleton order (eq. 5.7; stacked over frames this is the shape dataset of eq. 5.11).
    others : skeleton indices of the ``shape`` columns.
    """

    reference: int
    absolute: NDArray[np.float64]
    shape: NDArray[np.float64]
    others: NDArray[np.int64]

    def full_relative(self) -> NDArray[np.float64]:
        """``(n_frames, n_segments, 4)`` relative orientations, identity at the reference (eq. 5.6 layout)."""
        n_f = self.absolute.shape[0]
        out = rot.identity((n_f, len(self.others) + 1))
        out[:, self.others] = self.shape
        return out

    def flat(self) -> NDArray[np.float64]:
        """The shape as rows of a dataset matrix, ``(n_frames, 4 (n_segments - 1))`` (eq. 5.11)."""
        return self.shape.reshape(self.shape.shape[0], -1)

    def to_dict(self) -> dict[str, Any]:
        return {"reference": self.reference, "absolute": self.absolute.tolist(), "shape": self.shape.tolist(),
                "others": self.others.tolist()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PoseShape:
        return cls(int(d["reference"]), np.asarray(d["absolute"], float), np.asarray(d["shape"], float),
                   np.asarray(d["others"], dtype=np.int64))


def split_pose(skeleton: Skeleton, orientations: ArrayLike, reference: str | int = "pelvis") -> PoseShape:
    """Split global orientations into the reference's absolute orientation and the others relative to it
    (thesis eqs. 5.6-5.8). ``reference``: a segment name, body-model alias (default ``"pelvis"``) or index."""
    q = _check_orient(skeleton, orientations)
    r = skeleton.index(reference)
    others = np.array([i for i in range(skeleton.n_segments) if i != r], dtype=np.int64)
    q_ref = q[:, r]
    shape = rot.relative(q[:, others], q_ref[:, None, :])
    return PoseShape(r, q_ref.copy(), shape, others)


def join_pose(pose: PoseShape, absolute: ArrayLike | None = None) -> NDArray[np.float64]:
    """Back to global orientations ``(n_frames, n_segments, 4)``: ``q^i = q~ ⊗ q^{i,~}`` (the thesis's g^R).

    ``absolute`` replaces the stored reference orientation (``(4,)`` or ``(n_frames, 4)``): the thesis's
    "rotate a training shape by a newly measured ``q~``" (ch. 5.5.3)."""
    q_ref = pose.absolute if absolute is None else np.broadcast_to(np.asarray(absolute, float),
                                                                    pose.absolute.shape)
    n_f = pose.shape.shape[0]
    out = np.empty((n_f, len(pose.others) + 1, 4))
    out[:, pose.reference] = q_ref
    out[:, pose.others] = rot.apply_reference(q_ref[:, None, :], pose.shape)
    return out


def pose_positions(skeleton: Skeleton, orientations: ArrayLike, reference: str | int = "pelvis") -> NDArray[np.float64]:
    """g^FK as in thesis ch. 5.3: positions (m) with the ``reference`` segment's origin at ``[0, 0, 0]``,
    from the skeleton's constant offsets. Shape ``(n_frames, n_segments, 3)``."""
    return forward_kinematics(skeleton, orientations, anchor=reference)
