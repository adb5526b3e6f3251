"""BVH (Biovision Hierarchy) reader: the joint hierarchy and the raw channel matrix, exactly as in the file.

:func:`read_bvh` parses; it converts nothing. Offsets stay in the file's unit (centimetres for the Bandai-Namco
data), axes stay the file's (Y up), angles stay degrees. :meth:`inertia.body.motion.Motion.from_bvh` converts once
to the project's SI, Z-up world (``docs/conventions.md``). :meth:`BvhData.to_stream` is what
``open_recording``/``inertia info`` give for a BVH file: the channel matrix as a stream, in SI (degrees -> rad,
centimetres -> m) but in the file's axes and Euler angles, without the body model.

Supported
---------
- one ``ROOT`` hierarchy of ``JOINT`` s, each with an ``OFFSET`` and a ``CHANNELS`` line of any subset/order of
  ``Xposition Yposition Zposition Xrotation Yrotation Zrotation`` (ordinary BVH: 6 at the root, 3 rotations
  elsewhere; Bandai-Namco: 6 everywhere);
- ``End Site`` blocks (their offset is kept per joint in :attr:`BvhData.end_sites`);
- tokens spread over lines in any way in the hierarchy; one frame per line in the ``MOTION`` block.

Documented fallbacks
--------------------
- A leaf joint without an ``End Site`` block is accepted: it has no entry in :attr:`BvhData.end_sites` and is
  listed in ``metadata["leaves_without_end_site"]`` (the body model then gives that segment no end point rather
  than inventing one).
- ``nan`` tokens in the frame block are read as NaN and stay NaN (the body model marks those frames).

Bounds
------
Parsing is iterative (any nesting depth) and linear in time and memory in the file's size, i.e. in
joints x frames (a hierarchy 5,000 deep or 20,000 wide parses in about a second). The header cannot ask for
more than the file holds: a ``Frames:`` count above the number of lines after ``Frame Time`` is refused before
anything is read, and a joint declares at most 6 channels.

Errors
------
Everything else malformed raises :class:`~inertia.core.errors.FileFormatError` with the file, the 1-based line and,
where it applies, the field (``"Hips.Zrotation"``, ``"CHANNELS"``, ``"Frames"``): truncated hierarchy or frame
block, a missing ``{`` or an unbalanced ``}``, an ``End Site`` with children or channels, a frame line whose value
count differs from the hierarchy's channel count, a non-numeric value, an infinite value (``inf``, ``1e999``: refused,
never kept, unlike ``nan``), a non-finite ``OFFSET``, an unknown channel name, a channel count that disagrees with
the names listed, a ``Frames:`` count that disagrees with the lines present, duplicate joint names, a non-positive
frame time.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core import units
from inertia.core.errors import FileFormatError
from inertia.core.stream import Channel, SensorStream
from inertia.io._checks import check_channels, check_rate
from inertia.io._quirks import Quirks
from inertia.io._sniff import head_bytes, read_bytes

__all__ = ["CHANNEL_NAMES", "BvhData", "can_read", "frame_rate", "parse_bvh", "read_bvh"]

CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_CANON = {c.lower(): c for c in CHANNEL_NAMES}


@dataclass(frozen=True, eq=False)
class BvhData:
    """A parsed BVH file, in the file's own units and axes.

    Attributes
    ----------
    joints : joint names in file order (parents always precede their children), length ``n_joints``.
    parents : int array ``(n_joints,)``, parent index of each joint, ``-1`` for the root.
    offsets : float array ``(n_joints, 3)``, each joint's ``OFFSET`` in its parent's frame, file unit (cm for Bandai).
    channels : per joint, the tuple of its channel names in file order (canonical capitalisation).
    end_sites : ``{joint index: offset (3,)}`` for each ``End Site`` block, file unit, in that joint's frame.
    frame_time : seconds per frame (``Frame Time:``).
    frames : float array ``(n_frames, n_channels)``, the raw channel values (file unit; angles in degrees), NaN kept.
    metadata : ``source`` (path str), ``format`` ("bvh"), ``motion_line`` (1-based line of ``MOTION``),
        ``leaves_without_end_site`` (joint names).
    """

    joints: tuple[str, ...]
    parents: NDArray[np.int64]
    offsets: NDArray[np.float64]
    channels: tuple[tuple[str, ...], ...]
    end_sites: dict[int, NDArray[np.float64]]
    frame_time: float
    frames: NDArray[np.float64]
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def n_frames(self) -> int:
        return int(self.frames.shape[0])

    @property
    def n_channels(self) -> int:
        return int(sum(len(c) for c in self.channels))

    @property
    def rate(self) -> float:
        """Frame rate in Hz (``1 / frame_time``)."""
        return 1.0 / self.frame_time

    @property
    def channel_start(self) -> NDArray[np.int64]:
        """Column index in :attr:`frames` of each joint's first channel, ``(n_joints,)``."""
        counts = np.array([len(c) for c in self.channels], dtype=np.int64)
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)

    @property
    def channel_labels(self) -> tuple[str, ...]:
        """``"<joint>.<channel>"`` for each column of :attr:`frames`."""
        return tuple(f"{j}.{c}" for j, chans in zip(self.joints, self.channels, strict=True) for c in chans)

    def joint_channels(self, joint: str | int) -> NDArray[np.float64]:
        """The columns of ``joint``, shape ``(n_frames, len(channels[joint]))``."""
        i = self.joints.index(joint) if isinstance(joint, str) else int(joint)
        s = int(self.channel_start[i])
        return self.frames[:, s : s + len(self.channels[i])]

    def to_stream(self) -> SensorStream:
        """The channel matrix as a :class:`~inertia.core.stream.SensorStream` (what ``open_recording`` gives).

        Per joint with rotation channels ``"<joint>.rot"`` (kind ``angle``, rad from the file's degrees; the
        components are the axes in the file's channel order, intrinsic, e.g. ``("z", "x", "y")``: the joint's
        rotation relative to its parent in the file's Y-up axes) and per joint with position channels
        ``"<joint>.pos"`` (kind ``pos``, m from centimetres, the unit BVH files use and
        :meth:`inertia.body.motion.Motion.from_bvh` assumes by default; in the parent's frame, the root's in the
        file's Y-up world). Frame ``"world"`` for the root, ``"segment"`` (the parent's) for the others. Joint
        names that cannot be channel names (``"mixamorig:Hips"``) have their other characters replaced by ``_``;
        ``metadata["joints"]``/``["parents"]`` keep the hierarchy as in the file. The rate is :func:`frame_rate`'s;
        NaN values are kept and counted in one quirk. For segment orientations and joint positions in the
        project's Z-up world, read the file with ``Motion.from_bvh``.
        """
        src = self.metadata.get("source")
        quirks = Quirks(src)
        names = _channel_prefixes(self.joints)
        starts = self.channel_start
        chans: dict[str, Channel] = {}
        for j, chs in enumerate(self.channels):
            frame = "world" if j == 0 else "segment"
            for tail, unit, kind in (("rotation", "deg", "angle"), ("position", "cm", "pos")):
                cols = [int(starts[j]) + k for k, c in enumerate(chs) if c.endswith(tail)]
                if cols:
                    comps = tuple(chs[k - int(starts[j])][0].lower() for k in cols)
                    chans[f"{names[j]}.{tail[:3]}"] = Channel(self.frames[:, cols], unit, frame, comps, kind)
        check_channels(src, chans, missing=True, quirks=quirks)
        rate, note = frame_rate(self.frame_time)
        if note:
            quirks.note(note, warn=False)
        meta = {**self.metadata, "joints": list(self.joints), "parents": self.parents.tolist(),
                "frame_time": self.frame_time, "length_unit_assumed": "cm", "axes": "the file's (Y up)",
                "quirks": quirks.as_metadata()}
        return SensorStream.regular(rate, {k: ch.to_si() for k, ch in chans.items()}, metadata=meta)


def _channel_prefixes(joints: tuple[str, ...]) -> list[str]:
    """Each joint's name as a channel prefix (letters, digits, ``_``, ``-``), distinct."""
    out: list[str] = []
    seen: set[str] = set()
    for i, name in enumerate(joints):
        base = re.sub(r"[^A-Za-z0-9_\-]", "_", name) or "joint"
        pre = base if base not in seen else f"{base}_{i}"
        seen.add(pre)
        out.append(pre)
    return out


def frame_rate(frame_time: float) -> tuple[float, str | None]:
    """``(rate in Hz, note)`` for a ``Frame Time`` of ``frame_time`` s: ``1 / frame_time``, or the whole number it
    rounds to when the file wrote a rounded ``1/N`` (``0.0333333`` -> 30 Hz; then ``note`` says so, else None)."""
    rate = 1.0 / frame_time
    whole = round(rate)
    if abs(rate - whole) >= 1e-4 * rate:
        return rate, None
    note = None if rate == whole else f"Frame Time {frame_time} is a rounded 1/{whole}: rate set to {whole} Hz"
    return float(whole), note


def can_read(path: Path) -> bool:
    """Cheap sniff: a ``.bvh`` name or a file starting with ``HIERARCHY``. Never raises."""
    try:
        p = Path(path)
        if p.suffix.lower() == ".bvh":
            return True
        head = head_bytes(p, 64)
        return head is not None and head.lstrip().upper().startswith(b"HIERARCHY")
    except Exception:
        return False


def read_bvh(path: str | PathLike[str]) -> BvhData:
    """Read a BVH file (hierarchy + channel matrix, no unit conversion). See the module docstring for errors."""
    path = Path(path)
    raw = read_bytes(path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return parse_bvh(text, path=path)


class _Tokens:
    """Whitespace tokens of the hierarchy part, each with its 1-based line number, split one line at a time
    (memory stays that of one line, whatever the number of joints)."""

    def __init__(self, lines: list[str], path: Path | None) -> None:
        self.lines = lines
        self.path = path
        self.motion_line: int | None = None
        self._ln = 0  # 1-based number of the line whose tokens are in _toks
        self._toks: list[str] = []
        self._k = 0
        self._last_token_line = 1
        self._fill()

    def _fill(self) -> None:
        """Advance to the next line holding a token (stopping at ``MOTION``)."""
        while self._k >= len(self._toks) and self.motion_line is None and self._ln < len(self.lines):
            self._ln += 1
            toks = self.lines[self._ln - 1].split()
            if toks and toks[0].upper() == "MOTION":
                self.motion_line = self._ln
                self._toks, self._k = [], 0
                return
            self._toks, self._k = toks, 0

    @property
    def last_line(self) -> int:
        return len(self.lines)

    def peek(self) -> str | None:
        return self._toks[self._k] if self._k < len(self._toks) else None

    def line(self) -> int:
        return self._ln if self._k < len(self._toks) else self._last_token_line

    def next(self, expected: str) -> tuple[str, int]:
        if self._k >= len(self._toks):
            where = "before MOTION" if self.motion_line else "(file ends)"
            raise FileFormatError(self.path, f"unexpected end of hierarchy {where}: expected {expected}",
                                  line=self.motion_line or self.last_line)
        tok, ln = self._toks[self._k], self._ln
        self._k += 1
        self._last_token_line = ln
        if self._k == len(self._toks):
            self._fill()
        return tok, ln

    def expect(self, word: str, context: str = "") -> int:
        tok, ln = self.next(repr(word))
        if tok.upper() != word.upper():
            raise FileFormatError(self.path, f"expected {word!r}{context}, found {tok!r}", line=ln)
        return ln

    def number(self, what: str, field_name: str) -> float:
        tok, ln = self.next(what)
        try:
            v = float(tok)
        except ValueError:
            raise FileFormatError(self.path, f"expected a number for {what}, found {tok!r}", line=ln,
                                  field=field_name) from None
        if not math.isfinite(v):
            raise FileFormatError(self.path, f"{what} must be a finite number, found {tok!r}", line=ln,
                                  field=field_name)
        return v


class _Hierarchy:
    """The joint tree as it is read: flat lists, parents before children (what :class:`BvhData` holds)."""

    def __init__(self, tk: _Tokens, path: Path | None) -> None:
        self.tk = tk
        self.p = path
        self.joints: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[list[float]] = []
        self.channels: list[tuple[str, ...]] = []
        self.end_sites: dict[int, NDArray[np.float64]] = {}
        self.first_line: dict[str, int] = {}  # joint name -> line: O(1) duplicate check
        self.root_closed_line = 0

    def offset(self, owner: str) -> list[float]:
        self.tk.expect("OFFSET", f" after '{{' of {owner}")
        return [self.tk.number(f"OFFSET {ax} of {owner}", f"{owner}.OFFSET") for ax in "xyz"]

    def open_joint(self, name: str, parent: int, name_line: int) -> int:
        """Read ``{ OFFSET .. [CHANNELS ..]`` of a new joint; returns its index."""
        p, tk = self.p, self.tk
        if name in self.first_line:
            raise FileFormatError(p, f"duplicate joint name {name!r} (first at line {self.first_line[name]})",
                                  line=name_line)
        if name in ("{", "}"):
            raise FileFormatError(p, f"expected a joint name, found {name!r}", line=name_line)
        idx = len(self.joints)
        self.first_line[name] = name_line
        self.joints.append(name)
        self.parents.append(parent)
        tk.expect("{", f" opening joint {name}")
        self.offsets.append(self.offset(name))
        self.channels.append(self.channel_list(name) if (tk.peek() or "").upper() == "CHANNELS" else ())
        return idx

    def channel_list(self, name: str) -> tuple[str, ...]:
        p, tk = self.p, self.tk
        tk.expect("CHANNELS")
        n_tok, n_ln = tk.next("the channel count")
        try:
            n = int(n_tok)
        except ValueError:
            raise FileFormatError(p, f"channel count of {name} must be an integer, found {n_tok!r}",
                                  line=n_ln, field="CHANNELS") from None
        if n < 0 or n > len(CHANNEL_NAMES):
            raise FileFormatError(p, f"channel count of {name} must be 0..6, found {n}", line=n_ln,
                                  field="CHANNELS")
        names: list[str] = []
        for k in range(n):
            tok, tln = tk.next(f"channel {k + 1} of {n} of {name}")
            canon = _CANON.get(tok.lower())
            if canon is None:
                raise FileFormatError(
                    p, f"joint {name} declares {n} channels but {tok!r} is not a channel name "
                       f"(expected {n} of {', '.join(CHANNEL_NAMES)})", line=tln, field="CHANNELS")
            if canon in names:
                raise FileFormatError(p, f"channel {canon} repeated for joint {name}", line=tln, field="CHANNELS")
            names.append(canon)
        nxt = tk.peek()
        if nxt is not None and nxt.lower() in _CANON:
            raise FileFormatError(p, f"joint {name} declares {n} channels but lists more ({nxt!r})",
                                  line=tk.line(), field="CHANNELS")
        return tuple(names)

    def end_site(self, idx: int, ln: int) -> None:
        p, tk = self.p, self.tk
        name = self.joints[idx]
        tk.expect("Site", " after 'End'")
        if idx in self.end_sites:
            raise FileFormatError(p, f"joint {name} has more than one End Site", line=ln)
        tk.expect("{", f" opening the End Site of {name}")
        self.end_sites[idx] = np.array(self.offset(f"{name}/End Site"))
        tok, tln = tk.next(f"'}}' closing the End Site of {name}")
        if tok != "}":
            what = "children" if tok.upper() in ("JOINT", "END") else "anything but its OFFSET"
            raise FileFormatError(p, f"the End Site of {name} cannot have {what}: expected '}}', found {tok!r}",
                                  line=tln)

    def read(self, root: str, root_line: int) -> None:
        """The whole tree below ``ROOT``, iteratively (an explicit stack: any depth, no recursion)."""
        tk = self.tk
        stack = [self.open_joint(root, -1, root_line)]
        while stack:
            top = stack[-1]
            name = self.joints[top]
            tok, ln = tk.next(f"'JOINT', 'End Site' or '}}' closing joint {name}")
            up = tok.upper()
            if up == "}":
                stack.pop()
                self.root_closed_line = ln
            elif up == "JOINT":
                child, cln = tk.next("a joint name")
                stack.append(self.open_joint(child, top, cln))
            elif up == "END":
                self.end_site(top, ln)
            else:
                raise FileFormatError(self.p, f"unexpected {tok!r} inside joint {name}: expected 'JOINT', "
                                              "'End Site' or '}'", line=ln)


def parse_bvh(text: str, *, path: str | PathLike[str] | None = None) -> BvhData:
    """Parse BVH ``text`` (the content of a file); ``path`` only names the source in errors and metadata.

    Time and memory are linear in the file's size (joints x frames); any nesting depth is read. The ``MOTION``
    header is checked before the frames are read: a ``Frames:`` count larger than the number of lines left in the
    file is refused at once (naming the ``Frames`` line), so a header cannot make the reader allocate more than
    the file holds. Frame values must be finite numbers or ``nan`` (a missing value, kept as NaN): ``inf`` (or a
    literal that overflows to it, ``1e999``) is refused with its line and channel.
    """
    p = None if path is None else Path(path)
    lines = text.splitlines()
    tk = _Tokens(lines, p)
    if tk.peek() is None:
        if tk.motion_line is not None:
            raise FileFormatError(p, "expected 'HIERARCHY' before MOTION", line=tk.motion_line)
        raise FileFormatError(p, "empty file: expected 'HIERARCHY'", line=1)
    tk.expect("HIERARCHY")
    h = _Hierarchy(tk, p)
    tok, ln = tk.next("'ROOT'")
    if tok.upper() != "ROOT":
        raise FileFormatError(p, f"expected 'ROOT', found {tok!r}", line=ln)
    root, rln = tk.next("the root joint name")
    h.read(root, rln)
    extra = tk.peek()
    if extra is not None:
        if extra.upper() == "ROOT":
            raise FileFormatError(p, "a second ROOT hierarchy: only one skeleton per file is supported",
                                  line=tk.line())
        if extra == "}":
            raise FileFormatError(p, "unbalanced '}': the ROOT block is already closed", line=tk.line())
        raise FileFormatError(p, f"unexpected {extra!r} after the hierarchy (the '}}' at line {h.root_closed_line} "
                                 "closed ROOT: one '}' too many before it?): expected 'MOTION'", line=tk.line())
    if tk.motion_line is None:
        raise FileFormatError(p, "truncated file: no 'MOTION' section after the hierarchy", line=len(lines))
    joints, parents, channels, end_sites = h.joints, h.parents, h.channels, h.end_sites

    # --- MOTION header ---
    ml = tk.motion_line
    head: list[tuple[int, str]] = []
    for ln in range(ml + 1, len(lines) + 1):
        if lines[ln - 1].strip():
            head.append((ln, lines[ln - 1]))
            if len(head) == 2:
                break
    if len(head) < 2:
        raise FileFormatError(p, "truncated file: expected 'Frames:' and 'Frame Time:' after MOTION",
                              line=len(lines), field="Frames")
    (fl, fs), (tl, ts) = head[0], head[1]
    n_frames = _header_value(p, fs, fl, "Frames", int)
    frame_time = _header_value(p, ts, tl, "Frame Time", float)
    if n_frames < 0:
        raise FileFormatError(p, f"Frames must be >= 0, found {n_frames}", line=fl, field="Frames")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise FileFormatError(p, f"Frame Time must be a positive number of seconds, found {frame_time}",
                              line=tl, field="Frame Time")
    check_rate(p, "Frame Time", 1.0 / frame_time, line=tl)
    n_left = len(lines) - tl
    if n_frames > n_left:
        raise FileFormatError(p, f"truncated file: header says Frames: {n_frames} but only {n_left} line(s) follow "
                                 f"(lines {tl + 1}-{len(lines)})", line=fl, field="Frames")

    n_ch = int(sum(len(c) for c in channels))
    data_first = tl + 1
    frames = _parse_frames(p, lines[data_first - 1 :], data_first, n_frames, n_ch, joints, channels)

    has_child = np.zeros(len(joints), dtype=bool)
    has_child[np.asarray(parents[1:], dtype=np.int64)] = True
    leaves = [joints[i] for i in np.flatnonzero(~has_child) if int(i) not in end_sites]
    meta: dict[str, Any] = {
        "source": None if p is None else str(p),
        "format": "bvh",
        "motion_line": ml,
        "leaves_without_end_site": leaves,
    }
    return BvhData(
        joints=tuple(joints),
        parents=np.array(parents, dtype=np.int64),
        offsets=np.array(h.offsets, dtype=np.float64).reshape(-1, 3),
        channels=tuple(channels),
        end_sites=end_sites,
        frame_time=float(frame_time),
        frames=frames,
        metadata=meta,
    )


def _header_value(p: Path | None, s: str, ln: int, key: str, kind: type) -> Any:
    head, sep, val = s.partition(":")
    if not sep or head.strip().lower() != key.lower():
        raise FileFormatError(p, f"expected '{key}: <value>', found {s.strip()!r}", line=ln, field=key)
    try:
        return kind(val.strip())
    except ValueError:
        raise FileFormatError(p, f"{key} must be {'an integer' if kind is int else 'a number'}, "
                                 f"found {val.strip()!r}", line=ln, field=key) from None


def _parse_frames(
    p: Path | None,
    frame_lines: list[str],
    first_line: int,
    n_frames: int,
    n_ch: int,
    joints: list[str],
    channels: list[tuple[str, ...]],
) -> NDArray[np.float64]:
    """Fast path: numpy's C text parser on the whole block; on any doubt, a line-by-line diagnosis.

    ``frame_lines`` are the file's lines after ``Frame Time`` (``str.splitlines``, no line ends): ``loadtxt``
    reads the list as it is (the same rows as from the joined text, without building that text).
    """
    if n_frames == 0:
        if "\n".join(frame_lines).strip():
            raise FileFormatError(p, "Frames: 0 but frame lines follow", line=first_line, field="Frames")
        return np.zeros((0, n_ch))
    if n_ch == 0:
        raise FileFormatError(p, "the hierarchy declares no channels but Frames > 0", field="CHANNELS")
    arr: NDArray[np.float64] | None = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.loadtxt(frame_lines, dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        arr = None
    labels = [f"{j}.{c}" for j, cs in zip(joints, channels, strict=True) for c in cs]
    if arr is not None and arr.shape == (n_frames, n_ch):
        if np.isinf(arr).any():
            _refuse_inf(p, arr, frame_lines, first_line, labels)
        _refuse_impossible(p, arr, frame_lines, first_line, labels)
        return arr
    _diagnose_frames(p, "\n".join(frame_lines), first_line, n_frames, labels)
    raise FileFormatError(p, "frame block could not be read", line=first_line)  # pragma: no cover


_INF_REASON = "infinite value {t!r} in frame {k}: BVH values must be finite (write nan for a missing value)"


def _refuse_inf(p: Path | None, arr: NDArray[np.float64], frame_lines: list[str], first_line: int,
                labels: list[str]) -> None:
    """Raise for the first infinite value of ``arr``, naming its line (blank lines are not frames)."""
    row, col = (int(x) for x in np.argwhere(np.isinf(arr))[0])
    k = -1
    for ln, line in enumerate(frame_lines, start=first_line):
        toks = line.split()
        if toks:
            k += 1
            if k == row:
                raise FileFormatError(p, _INF_REASON.format(t=toks[col], k=row + 1), line=ln, field=labels[col])
    raise FileFormatError(p, f"infinite value in frame {row + 1}", field=labels[col])  # pragma: no cover


# The largest |value| a channel can hold: positions in the file's length unit (cm here, but m or mm elsewhere,
# so the bound is that of core.units.PHYSICAL_MAX["m"] in mm) and rotations in degrees (PHYSICAL_MAX["rad"]).
_MAX_POSITION = units.physical_limit("mm")
_MAX_ROTATION_DEG = units.physical_limit("deg")


def _refuse_impossible(p: Path | None, arr: NDArray[np.float64], frame_lines: list[str], first_line: int,
                       labels: list[str]) -> None:
    """Refuse a finite value beyond what its channel can physically be (a flipped exponent gives 1e34): the same
    policy as every reader (``inertia.io._checks``), with the line of the frame."""
    limits = np.array([_MAX_ROTATION_DEG if lb.endswith("rotation") else _MAX_POSITION for lb in labels])
    with np.errstate(invalid="ignore"):
        bad = np.abs(arr) > limits
    if not bad.any():
        return
    row, col = (int(x) for x in np.argwhere(bad)[0])
    line = first_line + _nonblank_index(frame_lines, row)
    unit = "deg" if labels[col].endswith("rotation") else "length unit"
    raise FileFormatError(p, f"value {arr[row, col]:.6g} in frame {row + 1} is beyond what a BVH channel can "
                          f"physically be (|value| <= {limits[col]:.3g} {unit}): damaged data?", line=line,
                          field=labels[col])


def _nonblank_index(frame_lines: list[str], row: int) -> int:
    """The offset in ``frame_lines`` of the ``row``-th non-blank line (blank lines are not frames)."""
    k = -1
    for i, line in enumerate(frame_lines):
        if line.split():
            k += 1
            if k == row:
                return i
    return len(frame_lines) - 1


def _diagnose_frames(p: Path | None, block_text: str, first_line: int, n_frames: int, labels: list[str]) -> None:
    """Find the first bad frame line (count, field count, non-numeric value; ``labels`` name the channels)."""
    n_ch = len(labels)
    k = 0
    last = first_line - 1
    for ln, line in enumerate(block_text.splitlines(), start=first_line):
        toks = line.split()
        if not toks:
            continue
        last = ln
        k += 1
        if k > n_frames:
            raise FileFormatError(p, f"more frame lines than the header's Frames: {n_frames}", line=ln,
                                  field="Frames")
        if len(toks) != n_ch:
            raise FileFormatError(
                p, f"frame {k} has {len(toks)} values, expected {n_ch} (the hierarchy's channel count)"
                   + (" - truncated file?" if k == n_frames or len(toks) < n_ch else ""),
                line=ln, field=f"frame {k}")
        for c, t in enumerate(toks):
            try:
                v = float(t)
            except ValueError:
                raise FileFormatError(p, f"non-numeric value {t!r} in frame {k}", line=ln,
                                      field=labels[c]) from None
            if np.isinf(v):
                raise FileFormatError(p, _INF_REASON.format(t=t, k=k), line=ln, field=labels[c])
    if k < n_frames:
        raise FileFormatError(p, f"truncated file: header says Frames: {n_frames}, found {k} frame lines",
                              line=max(last, first_line - 1), field="Frames")
