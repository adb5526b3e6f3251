"""Export a :class:`~inertia.body.motion.Motion` as BVH (opens in Blender or any mocap tool; re-imports identically).

The inverse of :meth:`Motion.from_bvh`: metres -> file unit (``scale`` m per unit, 0.01 = centimetres), Z up ->
Y up (``(x, y, z) -> (x, z, -y)``), segment-to-world orientations -> joint-local Euler angles in degrees in each
joint's channel order (intrinsic, file order). The channel layout:

- a skeleton read from a BVH keeps its layout (``Skeleton.bvh_channels``), so a Bandai file is written back with
  6 channels on every joint, in ``Zrotation Xrotation Yrotation`` order;
- otherwise: the root gets ``Xposition Yposition Zposition`` + 3 rotations, other joints 3 rotations, in
  ``rotation_order`` (default ``"ZXY"``); a joint gets position channels too when the motion's
  :attr:`~Motion.translations` move it away from its rest offset.

Values are written with ``precision`` significant digits (default 10): re-reading reproduces orientations to
~1e-9 rad and positions to ~1e-9 m. Frames with NaN are refused (BVH tools cannot read them): drop or fill first.
The time axis is written as ``Frame Time: 1/rate``; a motion's first time stamp is not stored.
"""

from __future__ import annotations

import io
from os import PathLike
from pathlib import Path

import numpy as np

from inertia.body import kinematics as kin
from inertia.body.motion import Motion
from inertia.body.skeleton import Y_UP_TO_Z_UP
from inertia.core import rotations as rot
from inertia.core.atomic import check_writable, write_text
from inertia.core.errors import ValidationError

__all__ = ["bvh_text", "write_bvh"]


def _layout(motion: Motion, rotation_order: str | None) -> list[tuple[str, ...]]:
    skel = motion.skeleton
    order = (rotation_order or "ZXY").upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise ValidationError(f"rotation_order must be a permutation of XYZ, got {rotation_order!r}")
    rot_ch = tuple(f"{a}rotation" for a in order)
    pos_ch = ("Xposition", "Yposition", "Zposition")
    out = []
    for j in range(skel.n_segments):
        src = skel.bvh_channels[j] if skel.bvh_channels is not None and rotation_order is None else None
        moves = False
        if motion.translations is not None and j > 0:
            moves = bool(np.nanmax(np.abs(motion.translations[:, j] - skel.offsets[j]), initial=0.0) > 1e-12)
        if src is not None:
            rots = tuple(c for c in src if c.endswith("rotation"))
            has_pos = any(c.endswith("position") for c in src)
            if len(rots) != 3:
                rots = rot_ch
            if moves and not has_pos:
                has_pos = True
            out.append((pos_ch + rots) if (has_pos or j == 0) else rots)
        else:
            out.append((pos_ch + rot_ch) if (j == 0 or moves) else rot_ch)
    return out


def _emit_hierarchy(lines: list[str], names: tuple[str, ...], children: tuple[tuple[int, ...], ...],
                    layout: list[tuple[str, ...]], offsets: list[str], ends: list[str | None]) -> None:
    """Append the ``ROOT`` block to ``lines``, depth first with an explicit stack (any depth, no recursion)."""
    stack: list[tuple[int, int, bool]] = [(0, 0, False)]  # (segment, depth, closing?)
    while stack:
        j, depth, closing = stack.pop()
        ind = "  " * depth
        if closing:
            if not children[j] and ends[j] is not None:
                lines += [f"{ind}  End Site", f"{ind}  {{", f"{ind}    OFFSET {ends[j]}", f"{ind}  }}"]
            lines.append(f"{ind}}}")
            continue
        lines += [f"{ind}{'ROOT' if j == 0 else 'JOINT'} {names[j]}", f"{ind}{{", f"{ind}  OFFSET {offsets[j]}",
                  f"{ind}  CHANNELS {len(layout[j])} {' '.join(layout[j])}"]
        stack.append((j, depth, True))
        stack.extend((c, depth + 1, False) for c in reversed(children[j]))


def bvh_text(motion: Motion, *, scale: float = 0.01, rotation_order: str | None = None, precision: int = 10) -> str:
    """The BVH file content for ``motion`` (see the module docstring)."""
    skel = motion.skeleton
    if not motion.valid().all():
        bad = int((~motion.valid()).sum())
        raise ValidationError(f"{bad} frame(s) hold NaN orientations/positions; BVH cannot store them - drop or "
                              "fill those frames first (Motion.slice, or interpolate)")
    for nm in skel.names:
        if not nm or any(ch.isspace() for ch in nm) or nm in ("{", "}"):
            raise ValidationError(f"segment name {nm!r} cannot be a BVH joint name (no whitespace or braces)")
    if not scale > 0:
        raise ValidationError(f"scale must be > 0 (m per file unit), got {scale}")
    layout = _layout(motion, rotation_order)
    to_file = Y_UP_TO_Z_UP.T / scale  # Z-up m -> Y-up file unit
    fmt = f"%.{int(precision)}g"

    def num(v: float) -> str:
        return "0" if abs(v) < 1e-9 else fmt % v

    offsets = skel.offsets @ to_file.T
    ends = skel.end_offsets @ to_file.T
    lines: list[str] = ["HIERARCHY"]
    _emit_hierarchy(lines, skel.names, skel.child_lists, layout, [" ".join(num(v) for v in o) for o in offsets],
                    [" ".join(num(v) for v in e) if np.all(np.isfinite(e)) else None for e in ends])
    n_f = motion.n_frames
    lines += ["MOTION", f"Frames: {n_f}", f"Frame Time: {num(1.0 / motion.rate)}"]

    c = kin.Y_UP_TO_Z_UP_QUAT
    local = kin.global_to_local(skel, motion.orientations)
    local_file = rot.multiply(rot.multiply(rot.inverse(c), local), c)
    trans = np.broadcast_to(skel.offsets, (n_f, skel.n_segments, 3)).copy()
    if motion.translations is not None:
        trans = np.where(np.isnan(motion.translations), trans, motion.translations)
    trans[:, 0] = motion.positions[:, 0]
    trans_file = trans @ to_file.T
    orders = ["".join(ch[0] for ch in chans if ch.endswith("rotation")) for chans in layout]
    angles: dict[int, np.ndarray] = {}
    for order in set(orders):  # one scipy call per Euler order
        js = [j for j, o in enumerate(orders) if o == order]
        ang_o = kin.quat_to_euler(local_file[:, js], order)
        angles.update({j: ang_o[:, k] for k, j in enumerate(js)})
    cols = []
    for j, chans in enumerate(layout):
        order = orders[j]
        ang = angles[j]
        for ch in chans:
            if ch.endswith("position"):
                cols.append(trans_file[:, j, "XYZ".index(ch[0])])
            else:
                cols.append(ang[:, order.index(ch[0])])
    mat = np.stack(cols, axis=1) if cols else np.zeros((n_f, 0))
    mat[np.abs(mat) < 1e-9] = 0.0  # rounding noise (1e-9 deg / file unit) written as a clean 0
    buf = io.StringIO()
    np.savetxt(buf, mat, fmt=fmt, delimiter=" ")
    return "\n".join(lines) + "\n" + buf.getvalue()


def write_bvh(
    motion: Motion,
    path: str | PathLike[str],
    *,
    scale: float = 0.01,
    rotation_order: str | None = None,
    precision: int = 10,
) -> Path:
    """Write ``motion`` to ``path`` as BVH; returns the path. ``rotation_order`` (e.g. ``"ZXY"``) forces one
    Euler order for every joint instead of the source layout. See the module docstring.

    The file is written atomically (:func:`inertia.core.atomic.write_text`): a reader never sees a partial file,
    and an existing ``path`` is kept intact when anything fails. A missing or unwritable folder raises
    :class:`ValidationError` before the work starts."""
    path = check_writable(path, what="BVH output")
    return write_text(path, bvh_text(motion, scale=scale, rotation_order=rotation_order, precision=precision))
