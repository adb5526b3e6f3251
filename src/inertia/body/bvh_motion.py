"""BVH <-> :class:`~inertia.body.motion.Motion`, both ways: the one place BVH numbers become SI and Z up, and back.

Reading (:meth:`Motion.from_bvh`, :meth:`Motion.from_bvh_data`):

- lengths: centimetres -> metres (``scale=0.01``, the Bandai-Namco unit; pass another for other rigs);
- axes: the BVH world is Y up; the project's is Z up: a rotation of +90 deg about x, ``(x, y, z) -> (x, -z, y)``
  (``C``). Positions map as ``p' = C p``; orientations as ``q' = C ⊗ q ⊗ C⁻¹``, i.e. each segment frame is the
  BVH joint frame re-expressed with the same change of axes, so the BVH rest pose (all channels 0) is still the
  identity and bone directions keep their local coordinates (a bone along local +x in the file stays along +x);
- rotation channels compose in the file's channel order, intrinsic (``Zrotation Xrotation Yrotation`` ->
  ``R = Rz·Rx·Ry``), see :func:`inertia.body.kinematics.euler_to_quat`;
- joints with position channels (all 22 Bandai joints; the root of ordinary BVH) take their per-frame local
  translation from them (kept in :attr:`Motion.translations`); the others use their ``OFFSET``.

Bad input, documented fallbacks: a leaf joint without ``End Site`` gets a NaN end point (listed in
``metadata["quirks"]``, no made-up length); zero-length bones are kept (FK stays exact) and listed;
frames with NaN channel values give NaN orientations/positions from the affected joint down the tree, with an
:class:`~inertia.core.errors.InertiaWarning` counting them. Labels are the caller's (``labels=``): the Bandai-Namco
file names and label files are read by :func:`inertia.datasets.bandai.read_bandai_motion`.

Writing (:func:`write_bvh`, :meth:`Motion.to_bvh`) is the inverse: metres -> file unit (``scale`` m per unit,
0.01 = centimetres), Z up -> Y up (``(x, y, z) -> (x, z, -y)``), segment-to-world orientations -> joint-local
Euler angles in degrees in each joint's channel order (intrinsic, file order). The channel layout:

- a skeleton read from a BVH keeps its layout (``Skeleton.bvh_channels``), so a Bandai file is written back with
  6 channels on every joint, in ``Zrotation Xrotation Yrotation`` order;
- otherwise: the root gets ``Xposition Yposition Zposition`` + 3 rotations, other joints 3 rotations, in
  ``rotation_order`` (default ``"ZXY"``); a joint gets position channels too when the motion's
  :attr:`~Motion.translations` move it away from its rest offset.

Values are written with ``precision`` significant digits (default 10): re-reading reproduces orientations to
~1e-9 rad and positions to ~1e-9 m. Frames with NaN are refused (BVH tools cannot read them): drop or fill first.
The time axis is written as ``Frame Time: 1/rate``; a motion's first time stamp is not stored.

:class:`BvhIO` carries the two directions as methods of ``Motion`` (which inherits it), so this module does not
import :mod:`inertia.body.motion` and ``Motion`` stays a container.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any, Self

import numpy as np

from inertia.body import kinematics as kin
from inertia.body.naming import body_model_map
from inertia.body.skeleton import Y_UP_TO_Z_UP, Skeleton
from inertia.core import rotations as rot
from inertia.core.atomic import check_writable, write_text
from inertia.core.errors import FileFormatError, ValidationError
from inertia.io._quirks import Quirks
from inertia.io.bvh import BvhData, frame_rate, read_bvh

__all__ = ["BvhIO", "bvh_text", "write_bvh"]


class BvhIO:
    """BVH reading and writing, mixed into :class:`~inertia.body.motion.Motion` (see the module docstring): the
    methods use the host's ``skeleton``, ``rate``, ``orientations``, ``positions`` and ``translations``."""

    @classmethod
    def from_bvh(cls, path: str | PathLike[str], *, scale: float = 0.01, labels: Mapping[str, Any] | None = None
                 ) -> Self:
        """Read a BVH file (see the module docstring for the conversions and fallbacks).

        ``scale`` converts the file's length unit to m (0.01 for centimetres). ``labels`` are attached as given
        (the Bandai-Namco labels of a file: :func:`inertia.datasets.bandai.read_bandai_motion`)."""
        return cls.from_bvh_data(read_bvh(Path(path)), scale=scale, labels=labels)

    @classmethod
    def from_bvh_data(cls, data: BvhData, *, scale: float = 0.01, labels: Mapping[str, Any] | None = None
                      ) -> Self:
        """Build from an already parsed :class:`~inertia.io.bvh.BvhData`."""
        quirks = Quirks(data.metadata.get("source"))
        n_f, n_j = data.n_frames, data.n_joints
        src = data.metadata.get("source")
        for j in np.flatnonzero(~np.all(np.isfinite(data.offsets), axis=1))[:1]:
            raise FileFormatError(src, f"OFFSET of joint {data.joints[j]} is not finite: {data.offsets[j]}",
                                  field=f"{data.joints[j]}.OFFSET")
        for j, e in data.end_sites.items():
            if not np.all(np.isfinite(e)):
                raise FileFormatError(src, f"End Site OFFSET of joint {data.joints[j]} is not finite: {e}",
                                      field=f"{data.joints[j]}/End Site.OFFSET")
        starts = data.channel_start
        local_bvh = rot.identity((n_f, n_j))
        trans_bvh = np.broadcast_to(data.offsets, (n_f, n_j, 3)).copy()
        has_pos = np.zeros(n_j, dtype=bool)
        groups: dict[str, list[tuple[int, list[int]]]] = {}
        for j, chans in enumerate(data.channels):
            rcols, order = [], ""
            for k, c in enumerate(chans):
                col = int(starts[j]) + k
                if c.endswith("rotation"):
                    rcols.append(col)
                    order += c[0].lower()
                else:
                    trans_bvh[:, j, "XYZ".index(c[0])] = data.frames[:, col]
                    has_pos[j] = True
            if order:
                groups.setdefault(order, []).append((j, rcols))
        for order, members in groups.items():
            js = [m[0] for m in members]
            cols = np.array([m[1] for m in members])  # (k, len(order))
            local_bvh[:, js] = kin.euler_to_quat(data.frames[:, cols], order)
        c = kin.Y_UP_TO_Z_UP_QUAT
        local = rot.multiply(rot.multiply(c, local_bvh), rot.inverse(c))
        trans = trans_bvh @ Y_UP_TO_Z_UP.T * scale

        aliases: dict[str, str] = {}
        try:
            aliases = body_model_map(data.joints, required=(), parents=data.parents)
        except ValidationError:  # pragma: no cover - required=() never raises
            aliases = {}
        has_child = np.zeros(n_j, dtype=bool)
        has_child[data.parents[1:]] = True
        leaves = [int(i) for i in np.flatnonzero(~has_child)]
        missing_end = [data.joints[i] for i in leaves if i not in data.end_sites]
        if missing_end:
            quirks.note(f"leaf joint(s) without End Site {missing_end}: their segment end point is NaN "
                        "(unknown), not invented", warn=False)
        skel = Skeleton.from_bvh_hierarchy(
            data.joints, data.parents, data.offsets, data.end_sites, bvh_channels=data.channels,
            aliases=aliases, scale=scale, metadata={"source": data.metadata.get("source")})
        zero = skel.zero_length()
        if zero:
            quirks.note(f"zero-length bone(s) into {list(zero)} (origin coincides with the parent's); kept",
                        warn=False)
        zero_end = [skel.names[i] for i in leaves
                    if np.all(np.isfinite(skel.end_offsets[i])) and np.linalg.norm(skel.end_offsets[i]) < 1e-12]
        if zero_end:
            quirks.note(f"End Site offset 0 for {zero_end}: those segments have zero length", warn=False)

        bad = ~np.all(np.isfinite(data.frames), axis=1)
        if bad.any():
            quirks.note(f"{int(bad.sum())} of {n_f} frames hold NaN/inf channel values; their orientations/positions "
                        "are NaN from the affected joint down the tree", stacklevel=4)

        glob = kin.local_to_global(skel, local)
        root_pos = trans[:, 0]
        nonroot_pos = bool(has_pos[1:].any())
        positions = kin.forward_kinematics(skel, glob, root_pos, translations=trans if nonroot_pos else None)
        rate, note = frame_rate(data.frame_time)
        if note:
            quirks.note(note, warn=False)
        meta = {"source": data.metadata.get("source"), "format": "bvh", "scale_to_m": scale,
                "frame_time": data.frame_time, "quirks": quirks.as_metadata(),
                "position_channels": [data.joints[i] for i in np.flatnonzero(has_pos)]}
        return cls(skel, rate, glob, positions, None, data.metadata.get("source"), dict(labels or {}),
                   trans if nonroot_pos else None, meta)

    def to_bvh(self, path: str | PathLike[str], **kwargs: Any) -> Path:
        """Write this motion as BVH (:func:`write_bvh`; ``kwargs``: ``scale``, ``rotation_order``, ``precision``)."""
        return write_bvh(self, path, **kwargs)


def _layout(motion: BvhIO, rotation_order: str | None) -> list[tuple[str, ...]]:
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


def bvh_text(motion: BvhIO, *, scale: float = 0.01, rotation_order: str | None = None, precision: int = 10) -> str:
    """The BVH file content for ``motion`` (see the module docstring)."""
    skel = motion.skeleton
    valid = np.all(np.isfinite(motion.orientations), axis=(1, 2)) & np.all(np.isfinite(motion.positions), axis=(1, 2))
    if not valid.all():
        bad = int((~valid).sum())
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
    n_f = motion.orientations.shape[0]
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
    motion: BvhIO,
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
