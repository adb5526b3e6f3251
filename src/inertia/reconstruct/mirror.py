"""Left/right mirroring of database rows (issue 20, item 3), derived in the world frame.

A pose is reflected across a vertical plane, the reflection ``M = I - 2 e eᵀ`` of the world's lateral axis ``e``
(world **y** by default: the lateral axis of a body facing +x, Z up, as :func:`inertia.body.example_motion`; the
features of eq. 5.21 and the heights of eq. 5.26 do not depend on the body's heading, so any vertical plane gives
the same features and only the stored pelvis heading changes). Each ``_L``/``_R`` (``_left``/``_right``) segment pair
is swapped, and the mirrored global orientation of segment ``σ(s)`` (the partner of ``s``) is

    R'_{σ(s)} = M R_s M · K_s,        K_s = M L_s,

where ``M R_s M`` is a proper rotation (quaternion ``[w, -v + 2 (e·v) e]``) and ``K_s`` a constant per-segment
correction: ``L_s`` is the reflection **in segment s's own frame** under which the rest pose is symmetric, i.e. it
maps the rest offsets of the children (and sensor sites) of ``s`` onto those of ``σ(s)``'s children. Then every
bone of the mirrored pose is the reflection of its partner's, ``R'_{σ(s)} b_{σ(c)} = M R_s L_s L_s b_c = M R_s b_c``,
so forward kinematics on the row's own skeleton gives the reflected positions (up to the skeleton's own left/right
asymmetry, :func:`rest_asymmetry`), and the mirrored rest pose is the reflected rest pose. Mirroring twice is the
identity because ``L_s = L_{σ(s)}`` (chosen per pair): ``M (M R M K_s) M K_{σ(s)} = R L_s L_{σ(s)} = R``.

Is the rest pose itself symmetric? Not under one world reflection: Bandai's zero-rotation pose has every bone along
its joint's local x, left limbs along +x and right limbs along -x, the hips' children apart in z and the shoulders
in y, so each segment needs its own ``L_s``: for Bandai the hips' is the z-flip, the spine, chest, neck, head and
root the y-flip (``K = I``), every limb segment the point reflection ``-I`` (``K_s = -M``, 180° about the lateral
axis). The rest offsets alone leave a choice where a segment's children all lie on one axis (a limb's bone along x
fits both the x-flip and ``-I``: the two differ by 180° of twist about the bone; a hand or toe has no child): that is
settled by the data, taking the candidate whose mirrored mean joint rotation (the chordal mean over database rows)
is nearest the partner's own mean joint rotation; for Bandai the winners are 0-11° from the partner's mean and the
losers 169-180°. Segments above the reference (Bandai's ``joint_Root``, a world helper) use no offset (the
reference's offset from them is a translation in the world, not body geometry) and are excluded from the metrics;
their position is forward kinematics from the pelvis (as for every row a database builds), so it is not reflected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inertia.body import Skeleton
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["MirrorMap", "mirror_map", "mirror_orientations", "partners", "rest_asymmetry"]

_REFLECTIONS = {"x": np.diag([-1.0, 1.0, 1.0]), "y": np.diag([1.0, -1.0, 1.0]), "z": np.diag([1.0, 1.0, -1.0]),
                "point": -np.eye(3)}
_SIDES = (("_L", "_R"), ("_left", "_right"), ("Left", "Right"), ("_l", "_r"))


def _other_side(name: str) -> str | None:
    for a, b in _SIDES:
        for x, y in ((a, b), (b, a)):
            if name.endswith(x):
                return name[: -len(x)] + y
            if name.startswith(x):
                return y + name[len(x):]
    return None


def partners(skeleton: Skeleton) -> NDArray[np.int64]:
    """Index of each segment's left/right partner (itself for a midline segment), by the ``_L``/``_R``,
    ``_left``/``_right``, ``Left``/``Right`` name suffixes or prefixes."""
    out = np.arange(skeleton.n_segments)
    for i, n in enumerate(skeleton.names):
        other = _other_side(n)
        if other is not None:
            if other not in skeleton.names:
                raise ValidationError(f"segment {n!r} has no mirror partner {other!r} in the skeleton")
            out[i] = skeleton.names.index(other)
    return out


@dataclass(frozen=True)
class MirrorMap(ResultMixin):
    """How a skeleton's rows mirror (module docstring).

    Attributes
    ----------
    partner : ``(S,)`` the partner segment ``σ(s)`` of each segment.
    reflections : per segment, ``L_s``'s name: ``"x"``, ``"y"``, ``"z"`` (that local axis negated) or ``"point"``.
    lateral_axis : the world axis ``e`` that ``M`` negates (0 x, 1 y).
    """

    partner: NDArray[np.int64]
    reflections: tuple[str, ...]
    lateral_axis: int = 1

    def corrections(self) -> NDArray[np.float64]:
        """``(S, 4)`` the quaternions of ``K_s = M L_s``."""
        m = np.eye(3)
        m[self.lateral_axis, self.lateral_axis] = -1.0
        return rot.canonical(rot.from_matrix(np.stack([m @ _REFLECTIONS[r] for r in self.reflections])))


def _reflect(q: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    """``M R M`` for the quaternions ``q`` (``[w, -v + 2 (e·v) e]``)."""
    out = q.copy()
    out[..., 1:] *= -1.0
    out[..., 1 + axis] *= -1.0
    return out


def mirror_orientations(glob: NDArray[np.float64], mm: MirrorMap) -> NDArray[np.float64]:
    """``(n, S, 4)`` mirrored segment-to-world orientations: ``R'_{σ(s)} = M R_s M K_s`` (module docstring)."""
    g = np.asarray(glob, dtype=np.float64)
    src = mm.partner  # the mirrored segment t takes its source from σ(t) (σ is an involution)
    k = mm.corrections()[src]
    return rot.multiply(_reflect(g[:, src], mm.lateral_axis), k)


def _offset_error(skeleton: Skeleton, s: int, refl: NDArray[np.float64], sigma: NDArray[np.int64],
                  skip: set[int]) -> float:
    kids = [c for c in np.flatnonzero(skeleton.parents == s) if c not in skip]
    return float(sum(np.linalg.norm(refl @ skeleton.offsets[c] - skeleton.offsets[sigma[c]]) for c in kids))


def _rotation_mean(m: NDArray[np.float64]) -> NDArray[np.float64]:
    u, _, vt = np.linalg.svd(m.mean(axis=0))
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    return r


def mirror_map(skeleton: Skeleton, glob: NDArray[np.float64], reference: int, *, lateral_axis: int = 1,
               tol_m: float = 0.01) -> MirrorMap:
    """Choose each segment's ``L_s`` (module docstring): the reflections whose rest-offset mismatch (m, summed over
    the children) is within ``tol_m`` of the pair's best, and among those the one whose mirrored mean joint rotation
    over the poses ``glob`` ``(n, S, 4)`` (segment-to-world) is nearest the partner's."""
    if lateral_axis not in (0, 1):
        raise ValidationError(f"lateral_axis must be 0 (x) or 1 (y), the world's horizontal axes, got {lateral_axis!r}")
    g = np.asarray(glob, dtype=np.float64)
    if g.ndim != 3 or g.shape[1:] != (skeleton.n_segments, 4) or g.shape[0] == 0:
        raise ValidationError(f"glob must have shape (n >= 1, {skeleton.n_segments}, 4), got {g.shape}")
    sigma = partners(skeleton)
    par = skeleton.parents
    above = set()
    p = int(par[reference])
    while p >= 0:
        above.add(p)
        p = int(par[p])
    skip = {reference}  # the reference's offset from a helper root is a world translation
    mat = rot.to_matrix(g)
    m = np.eye(3)
    m[lateral_axis, lateral_axis] = -1.0
    chosen: dict[int, str] = {}
    for s in range(skeleton.n_segments):
        if s in chosen:
            continue
        t = int(sigma[s])
        err = {k: _offset_error(skeleton, s, r, sigma, skip) + (0.0 if t == s else _offset_error(
            skeleton, t, r, sigma, skip)) for k, r in _REFLECTIONS.items()}
        ok = [k for k in _REFLECTIONS if err[k] <= min(err.values()) + tol_m]
        p = int(par[s])
        true_local = mat[:, t] if p < 0 else np.swapaxes(mat[:, int(par[t])], -1, -2) @ mat[:, t]
        target = _rotation_mean(true_local)
        best, best_angle = ok[0], np.inf
        for k in ok:
            gs = m @ mat[:, s] @ _REFLECTIONS[k]
            if p >= 0:
                gp = m @ mat[:, p] @ _REFLECTIONS[chosen[p]]
                gs = np.swapaxes(gp, -1, -2) @ gs
            mean = _rotation_mean(gs)
            angle = float(np.arccos(np.clip((np.trace(mean.T @ target) - 1.0) / 2.0, -1.0, 1.0)))
            if angle < best_angle - 1e-9:
                best, best_angle = k, angle
        chosen[s] = chosen[t] = best
    return MirrorMap(sigma, tuple(chosen[s] for s in range(skeleton.n_segments)), lateral_axis)


def rest_asymmetry(skeleton: Skeleton, mm: MirrorMap, reference: int) -> float:
    """Largest left/right mismatch (m) of the rest offsets under the chosen reflections, summed along each
    segment's chain from ``reference``: an upper bound of how far a mirrored row's positions (pelvis frame) are
    from the reflection of the source's (body segments only)."""
    refl = {s: _REFLECTIONS[r] for s, r in enumerate(mm.reflections)}
    par = skeleton.parents
    worst = 0.0
    for c in range(skeleton.n_segments):
        total, i = 0.0, c
        while i != reference and par[i] >= 0:
            p = int(par[i])
            total += float(np.linalg.norm(refl[p] @ skeleton.offsets[i] - skeleton.offsets[mm.partner[i]]))
            i = p
        if i == reference:
            worst = max(worst, total)
    return worst

