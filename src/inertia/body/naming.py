"""Segment naming: BVH joint names -> the thesis's body model, and the 5 sensor sites of thesis fig. 5.2.

Body model (``BODY_SEGMENTS``): pelvis, chest, head, upper_arm_{left,right}, forearm_{left,right},
hand_{left,right}, thigh_{left,right}, shank_{left,right}, foot_{left,right}. Rigs often have more joints; those
get the optional names of ``EXTRA_SEGMENTS`` (root, spine, neck, shoulder_*, toes_*) or stay unnamed.

- :data:`BANDAI` is the exact table for the Bandai-Namco 22-joint rig.
- :func:`match_joint` is a generic matcher for other rigs (Mixamo ``mixamorig:LeftForeArm``, CMU ``LeftUpLeg``,
  ``l_hip``, ``RightKnee`` ...): it normalises the name, finds the side and the part.
- :func:`body_model_map` maps a whole rig and raises :class:`ValidationError` naming what it cannot place.
- :func:`sensor_sites` gives the fig. 5.2 sites on a skeleton: segment + offset in that segment's frame.

Sensor sites (fig. 5.2: pelvis, both wrists, both ankles): a wrist sensor rides on the **forearm** at its distal
end (the wrist joint = origin of the hand segment); an ankle sensor rides on the **shank** at its distal end (the
ankle joint = origin of the foot segment); the pelvis sensor sits at the pelvis origin.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = [
    "BANDAI",
    "BODY_SEGMENTS",
    "EXTRA_SEGMENTS",
    "SENSOR_SITES",
    "SensorSite",
    "body_model_map",
    "match_joint",
    "sensor_sites",
]

BODY_SEGMENTS = (
    "pelvis", "chest", "head",
    "upper_arm_left", "upper_arm_right", "forearm_left", "forearm_right", "hand_left", "hand_right",
    "thigh_left", "thigh_right", "shank_left", "shank_right", "foot_left", "foot_right",
)
EXTRA_SEGMENTS = ("root", "spine", "neck", "shoulder_left", "shoulder_right", "toes_left", "toes_right")

BANDAI: dict[str, str] = {
    "joint_Root": "root",
    "Hips": "pelvis",
    "Spine": "spine",
    "Chest": "chest",
    "Neck": "neck",
    "Head": "head",
    "Shoulder_L": "shoulder_left",
    "UpperArm_L": "upper_arm_left",
    "LowerArm_L": "forearm_left",
    "Hand_L": "hand_left",
    "Shoulder_R": "shoulder_right",
    "UpperArm_R": "upper_arm_right",
    "LowerArm_R": "forearm_right",
    "Hand_R": "hand_right",
    "UpperLeg_L": "thigh_left",
    "LowerLeg_L": "shank_left",
    "Foot_L": "foot_left",
    "Toes_L": "toes_left",
    "UpperLeg_R": "thigh_right",
    "LowerLeg_R": "shank_right",
    "Foot_R": "foot_right",
    "Toes_R": "toes_right",
}
"""Bandai-Namco joint name -> body-model name (all 22 joints)."""

# (body-model part, regex on the normalised name without side). Order matters: first match wins.
_PARTS: tuple[tuple[str, str], ...] = (
    ("forearm", r"(fore|lower|low)arm|elbow|radius|ulna"),
    ("upper_arm", r"(upper|up)arm|humerus|^arm$"),
    ("hand", r"hand|wrist|palm"),
    ("shoulder", r"shoulder|clavicle|collar"),
    ("shank", r"(lower|low)leg|^leg$|shin|calf|knee|tibia|crus"),
    ("thigh", r"(upper|up)leg|thigh|femur|^hip(joint)?$"),
    ("toes", r"toe"),
    ("foot", r"foot|ankle"),
    ("head", r"^head$|skull|head(top)?$"),
    ("neck", r"neck"),
    ("chest", r"chest|thorax|spine(2|3)|upperback|sternum|^t8$"),
    ("spine", r"spine|abdomen|back|torso|waist|lumbar|^l[1-5]$|^t1[0-2]$"),
    ("pelvis", r"pelvis|hips|^hip$|sacrum|root$"),
)
_SIDED = {"forearm", "upper_arm", "hand", "shoulder", "shank", "thigh", "toes", "foot"}


def _normalise(name: str) -> str:
    n = name.split(":")[-1]  # mixamorig:LeftArm
    n = re.sub(r"([a-z])([A-Z])", r"\1_\2", n)  # camelCase -> camel_Case
    return n.lower()


def _side(tokens: list[str]) -> tuple[str | None, list[str]]:
    side = None
    rest = []
    for t in tokens:
        if t in ("l", "left", "lft") and side in (None, "left"):
            side = "left"
        elif t in ("r", "right", "rt") and side in (None, "right"):
            side = "right"
        else:
            rest.append(t)
    if side is None and rest:
        # glued prefixes/suffixes: "lhip", "rknee", "handl"
        joined = "".join(rest)
        m = re.fullmatch(r"(left|right)(.+)|(.+?)(left|right)", joined)
        if m:
            side = m.group(1) or m.group(4)
            rest = [m.group(2) or m.group(3)]
        else:
            m = re.fullmatch(r"([lr])(hip|knee|ankle|foot|toe|shoulder|elbow|wrist|hand|arm|leg|thigh|shin|"
                             r"up_?leg|fore_?arm|collar|clavicle|uparm|lowarm|lowleg)(.*)", joined)
            if m:
                side = "left" if m.group(1) == "l" else "right"
                rest = [m.group(2) + m.group(3)]
    return side, rest


def match_joint(name: str, *, strict: bool = False) -> str | None:
    """Body-model name (``BODY_SEGMENTS`` or ``EXTRA_SEGMENTS``) of a joint name from any rig, or ``None``.

    Exact Bandai names first; otherwise the name is normalised (namespace dropped, camelCase split, lower case),
    the side found (``L``/``Left``/``l_``/``_r``...), and the part matched by keyword. Joints such as fingers
    (``LeftHandIndex1``) or ``End`` markers return ``None``; with ``strict=True`` an unplaceable joint raises
    :class:`ValidationError` naming it instead.
    """
    part = _match(name)
    if part is None and strict:
        raise ValidationError(
            f"cannot place joint {name!r} on the body model: no side/part keyword recognised (body-model names: "
            f"{', '.join(BODY_SEGMENTS + EXTRA_SEGMENTS)}); pass an explicit mapping for this rig")
    return part


def _match(name: str) -> str | None:
    if name in BANDAI:
        return BANDAI[name]
    n = _normalise(name)
    if re.search(r"index|middle|ring|pinky|thumb|finger|eye|jaw|end|nub|site|twist|roll", n):
        return None
    tokens = [t for t in re.split(r"[_\-\s\.]+", n) if t]
    side, rest = _side(tokens)
    body = "".join(rest)
    if not body:
        return None
    for part, pattern in _PARTS:
        if re.search(pattern, body):
            if part in _SIDED:
                if side is None:
                    if part == "thigh" and body.startswith("hip"):
                        return "pelvis"
                    return None
                return f"{part}_{side}"
            if side is not None and part not in ("pelvis",):
                return None
            if part == "pelvis" and body in ("root",):
                return "root"
            return part
    return None


def body_model_map(
    names: Sequence[str],
    *,
    required: Iterable[str] = BODY_SEGMENTS,
    parents: Sequence[int] | NDArray[np.int64] | None = None,
) -> dict[str, str]:
    """Map a rig's joint ``names`` onto body-model names: returns ``{body-model name: joint name}``.

    When several joints match one part (``Spine``, ``Spine1``, ``Spine2`` all "spine"), the one closest to the
    root is kept for ``pelvis``/``spine``/``root``, the most distal for the others (``parents`` gives depth; without
    it, file order). Raises :class:`ValidationError` listing every part of ``required`` that no joint matches,
    together with the joints that could not be placed, so a wrong skeleton is never returned silently.
    """
    depth = None
    if parents is not None:
        par = np.asarray(parents)
        depth = np.zeros(len(names), dtype=int)
        for i in range(1, len(names)):
            depth[i] = depth[par[i]] + 1 if par[i] >= 0 else 0
    found: dict[str, list[int]] = {}
    unplaced = []
    for i, nm in enumerate(names):
        part = match_joint(nm)
        if part is None:
            unplaced.append(nm)
        else:
            found.setdefault(part, []).append(i)
    out = {}
    for part, idx in found.items():
        key = (lambda i: (depth[i], i)) if depth is not None else (lambda i: i)
        pick = min(idx, key=key) if part in ("pelvis", "spine", "root") else max(idx, key=key)
        out[part] = names[pick]
    if "chest" not in out and len(found.get("spine", [])) > 1:  # CMU: LowerBack, Spine, Spine1 -> chest = Spine1
        key = (lambda i: (depth[i], i)) if depth is not None else (lambda i: i)
        out["chest"] = names[max(found["spine"], key=key)]
    missing = [p for p in required if p not in out]
    if missing:
        raise ValidationError(
            f"cannot place body-model segment(s) {missing} on this rig: no joint name matches them. "
            f"Joints not placed: {unplaced or 'none'}. Pass an explicit mapping (body-model name -> joint name) "
            "instead.")
    return out


@dataclass(frozen=True)
class SensorSite(ResultMixin):
    """A sensor site: the body-model ``segment`` it rides on, the skeleton segment name, and its position
    ``offset`` (m) in that segment's frame."""

    name: str
    segment: str
    joint: str
    offset: tuple[float, float, float]


SENSOR_SITES: dict[str, tuple[str, str | None]] = {
    "pelvis": ("pelvis", None),
    "wrist_left": ("forearm_left", "hand_left"),
    "wrist_right": ("forearm_right", "hand_right"),
    "ankle_left": ("shank_left", "foot_left"),
    "ankle_right": ("shank_right", "foot_right"),
}
"""Fig. 5.2 site -> (segment it rides on, body-model segment whose origin marks the site; None = own origin)."""


def sensor_sites(skeleton: object, aliases: Mapping[str, str] | None = None) -> dict[str, SensorSite]:
    """The 5 sensor sites of thesis fig. 5.2 on ``skeleton`` (a :class:`~inertia.body.skeleton.Skeleton`).

    ``aliases`` (body-model -> segment name) defaults to ``skeleton.aliases``. The wrist site is the forearm's
    distal end (the hand segment's origin expressed in the forearm frame = the hand's rest offset), likewise the
    ankle on the shank. Raises :class:`ValidationError` when a needed segment is not mapped.
    """
    al = dict(aliases if aliases is not None else skeleton.aliases)  # type: ignore[attr-defined]
    need = {p for seg, mark in SENSOR_SITES.values() for p in (seg, mark) if p}
    missing = sorted(p for p in need if p not in al)
    if missing:
        raise ValidationError(f"cannot place the fig. 5.2 sensor sites: body-model segment(s) {missing} are not "
                              "mapped on this skeleton (see inertia.body.naming.body_model_map)")
    out = {}
    for site, (seg, mark) in SENSOR_SITES.items():
        joint = al[seg]
        if mark is None:
            off = (0.0, 0.0, 0.0)
        else:
            i_mark = skeleton.index(al[mark])  # type: ignore[attr-defined]
            i_seg = skeleton.index(joint)  # type: ignore[attr-defined]
            if int(skeleton.parents[i_mark]) != i_seg:  # type: ignore[attr-defined]
                raise ValidationError(f"site {site}: {al[mark]} is not a child of {joint}; cannot place the site")
            off = tuple(float(x) for x in skeleton.offsets[i_mark])  # type: ignore[attr-defined]
        out[site] = SensorSite(site, seg, joint, off)  # type: ignore[arg-type]
    return out
