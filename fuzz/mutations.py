"""The cases of the fuzz campaign: deterministic corruptions of each format's seed.

:func:`cases` gives, for one format, first the structured cases (the seed itself as a control, empty, garbage
with the right extension, truncation at several points, flipped bytes in the header and in the body, the
format-aware mutations of :data:`EXTRA`), then random ones (truncate, overwrite, insert, delete bytes; for text
formats also junk tokens and dropped, repeated, swapped or blank lines) up to the number asked. Case ``i`` of a
format depends only on the seed number, the format and ``i``: the case list is the same on every machine.
"""

from __future__ import annotations

import io
import json
import random
import re
import struct
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from fuzz.seeds import Files, FormatSpec

__all__ = ["EXTRA", "Case", "case_by_id", "cases"]

_NUM = re.compile(rb"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_JUNK = [b"abc", b"", b"1.2.3", b"-", b"1e999", b"0x1F", b"\x00", b"\xd9\xa1", b"--5", b"1,5", b"\xff\xfe", b"1e"]
HUGE = 10**11


@dataclass(frozen=True)
class Case:
    """One fuzz case: ``files`` (``{relative path: bytes}``) written to a fresh folder, then ``main`` is read.

    ``preserving``: the mutation should not change what is read (compare with the seed); ``nonfinite``: it wrote
    inf (or an implausible 1e34) into a numeric field, which must be refused or reported as a quirk (NaN is a
    missing sample, kept NaN: cases writing NaN are not flagged).
    """

    id: str
    format: str
    mutation: str
    main: str
    files: Files
    preserving: bool = False
    nonfinite: bool = False
    invalid: bool = False  # the format forbids what it wrote (time as strings, a rate of 1e300): reading it is wrong
    special: str | None = None  # "fifo" or "zero": main is made a FIFO, or a symlink to /dev/zero, not a file


Mutant = tuple[str, bytes, dict[str, Any]]  # (mutation label, new bytes of main, flags)


# ---- generic byte and text mutations ------------------------------------------------------------------------
def _flip(data: bytes, rng: random.Random, lo: int, hi: int, k: int) -> bytes:
    buf = bytearray(data)
    for _ in range(k):
        pos = rng.randrange(lo, max(hi, lo + 1))
        buf[pos] = (buf[pos] + rng.randrange(1, 256)) % 256
    return bytes(buf)


def _header_end(data: bytes) -> int:
    return max(1, min(512, len(data) // 4))


def _delim(line: bytes) -> bytes:
    for d in (b",", b";", b"\t", b" "):
        if d in line:
            return d
    return b","


def _numeric_lines(data: bytes) -> list[int]:
    lines = data.split(b"\n")
    return [i for i, ln in enumerate(lines) if sum(bool(_NUM.match(f.strip())) for f in ln.split(_delim(ln))) >= 2]


def _replace_field(data: bytes, rng: random.Random, token: bytes) -> bytes:
    """Replace one numeric field of a data line (from the second half of the numeric lines) with ``token``."""
    lines = data.split(b"\n")
    idx = _numeric_lines(data)
    if not idx:
        return data + token
    li = rng.choice(idx[len(idx) // 2:])
    d = _delim(lines[li])
    fields = lines[li].split(d)
    num = [k for k, f in enumerate(fields) if _NUM.match(f.strip())]
    fields[rng.choice(num[1:] or num)] = token  # not the first numeric field: often the time or a counter
    lines[li] = d.join(fields)
    return b"\n".join(lines)


def _random_ops(data: bytes, rng: random.Random, text: bool) -> tuple[str, bytes]:
    ops = ["truncate", "flip", "insert", "delete"] + (["junk", "dup_line", "drop_line", "swap_lines", "blank"]
                                                      if text else [])
    done = []
    for op in [rng.choice(ops) for _ in range(rng.randint(1, 3))]:
        if not data:
            break
        lines = data.split(b"\n")
        li = rng.randrange(len(lines))
        if op == "truncate":
            pos = rng.randrange(len(data))
            data, op = data[:pos], f"truncate@{pos}"
        elif op == "flip":
            data = _flip(data, rng, 0, len(data), rng.randint(1, 8))
        elif op == "insert":
            pos = rng.randrange(len(data) + 1)
            data = data[:pos] + rng.randbytes(rng.randint(1, 16)) + data[pos:]
        elif op == "delete":
            pos = rng.randrange(len(data))
            data = data[:pos] + data[pos + rng.randint(1, 64):]
        elif op == "junk":
            data = _replace_field(data, rng, rng.choice(_JUNK))
        elif op == "dup_line":
            data = b"\n".join(lines[:li + 1] + lines[li:])
        elif op == "drop_line" and len(lines) > 1:
            data = b"\n".join(lines[:li] + lines[li + 1:])
        elif op == "swap_lines" and len(lines) > 2:
            lj = rng.randrange(len(lines))
            lines[li], lines[lj] = lines[lj], lines[li]
            data = b"\n".join(lines)
        elif op == "blank":
            data = b"\n".join(lines[:li] + [b""] + lines[li:])
        done.append(op)
    return "random:" + "+".join(done), data


def _structured(data: bytes, rng: random.Random) -> list[Mutant]:
    n = len(data)
    out: list[Mutant] = [("seed", data, {"preserving": True}), ("empty", b"", {}),
                         ("garbage", rng.randbytes(n), {})]
    for frac in (0.0, 0.1, 0.5, 0.9):
        pos = max(1, int(n * frac))
        out.append((f"truncate@{pos}", data[:pos], {}))
    out.append((f"truncate@{n - 1}", data[:n - 1], {}))
    h = _header_end(data)
    for k in (1, 4):
        out.append((f"flip-header x{k}", _flip(data, rng, 0, h, k), {}))
        out.append((f"flip-body x{k}", _flip(data, rng, h, n, k), {}))
    return out


# ---- format-aware mutations ---------------------------------------------------------------------------------
def _text_nonfinite(spec: FormatSpec, data: bytes, rng: random.Random) -> list[Mutant]:
    return [(f"nonfinite:{t.decode()}", _replace_field(data, rng, t), {"nonfinite": t != b"nan"})
            for t in (b"inf", b"-inf", b"nan", b"1e34")]


def _huge_row(spec: FormatSpec, data: bytes, rng: random.Random) -> list[Mutant]:
    lines = data.split(b"\n")
    idx = _numeric_lines(data)
    if not idx:
        return []
    li = idx[len(idx) // 2]
    d = _delim(lines[li])
    fields = lines[li].split(d)
    lines[li] = d.join(fields * (200_000 // len(fields) + 1))
    return [("huge_row:200000 fields", b"\n".join(lines), {})]


def _huge_number(spec: FormatSpec, data: bytes, rng: random.Random) -> list[Mutant]:
    return [("huge_number:1e308", _replace_field(data, rng, b"1e308"), {"nonfinite": True}),
            ("huge_number:9x400", _replace_field(data, rng, b"9" * 400), {"nonfinite": True})]


def _crlf(spec: FormatSpec, data: bytes, rng: random.Random) -> list[Mutant]:
    return [("crlf", data.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n"), {"preserving": True})]


def _bvh_hierarchy(n: int, deep: bool) -> bytes:
    """A BVH of ``n`` joints below the root, all in one chain (``deep``) or all siblings; two frames."""
    out = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0",
           "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for k in range(n):
        out += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
        if not deep:
            out += ["End Site", "{", "OFFSET 0 1 0", "}", "}"]
    if deep:
        out += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    out += ["}", "MOTION", "Frames: 2", "Frame Time: 0.0333333"]
    row = " ".join(["0"] * (6 + 3 * n))
    return ("\n".join(out + [row, row]) + "\n").encode()


def _sub(data: bytes, old: bytes, new: bytes) -> bytes:
    return data.replace(old, new, 1)


def _mat(spec: FormatSpec, data: bytes, rng: random.Random, what: str) -> list[Mutant]:
    from fuzz.seeds import _savemat, broad_fields, qmt_content

    out = []
    if what == "nonfinite":
        for v in (np.inf, -np.inf, 1e34):
            c = broad_fields() if spec.name == "broad" else qmt_content()
            if spec.name == "broad":
                c["imu_gyr"][7, 1] = v
            else:
                c[next(k for k in c if k != "t")]["gyr"][7, 1] = v
            out.append((f"mat_nonfinite:{v}", _savemat(c), {"nonfinite": True}))
    else:
        for v in (0.0, -1.0, np.nan, 1e300):
            c = broad_fields()
            c["sampling_rate"] = np.array([[v]])
            out.append((f"mat_bad_rate:{v}", _savemat(c), {"invalid": True}))
    return out


def _c3d(spec: FormatSpec, data: bytes, rng: random.Random, what: str) -> list[Mutant]:
    if what == "huge_counts":
        return [("c3d_huge_counts:points=65535", data[:2] + struct.pack("<H", 65535) + data[4:], {}),
                ("c3d_huge_counts:last_frame=65535", data[:8] + struct.pack("<H", 65535) + data[10:], {}),
                ("c3d_huge_counts:analog=65535", data[:4] + struct.pack("<H", 65535) + data[6:], {})]
    n_points, = struct.unpack("<H", data[2:4])
    start = (struct.unpack("<H", data[16:18])[0] - 1) * 512
    out = []
    for frame, comp, v in ((3, 0, np.inf), (5, 1, np.nan), (7, 2, 3e34)):
        off = start + (frame * n_points * 4 + comp) * 4
        out.append((f"c3d_nonfinite:{v}@frame{frame}", data[:off] + struct.pack("<f", v) + data[off + 4:],
                    {"nonfinite": not np.isnan(v)}))
    return out


def _xdf(spec: FormatSpec, data: bytes, rng: random.Random, what: str) -> list[Mutant]:
    from fuzz.seeds import xdf_bytes

    if what == "huge_channels":
        return [("xdf_huge_channels:1e9", xdf_bytes(channel_count=10**9), {}),
                ("xdf_huge_channels:0", xdf_bytes(channel_count=0), {})]
    if what == "huge_count":
        return [("xdf_huge_count:1e11", xdf_bytes(declared_samples=HUGE), {})]
    if what == "bad_rate":
        return [(f"xdf_bad_rate:{r}", xdf_bytes(srate=r), {"invalid": True}) for r in ("nan", "inf", "-100", "1e300")]
    return [(f"xdf_nonfinite:{v}", xdf_bytes(value=(9, 3, v)), {"nonfinite": True}) for v in (np.inf, 3e34)]


# npz: members rebuilt by hand (a raw deflate writer for the bomb, zipfile for the rest)
def _npy(arr: np.ndarray, **kw: bool) -> bytes:
    b = io.BytesIO()
    np.save(b, arr, **kw)
    return b.getvalue()


def _npy_header(shape: tuple[int, ...], descr: str = "<f8") -> bytes:
    b = io.BytesIO()
    np.lib.format.write_array_header_1_0(b, {"descr": descr, "fortran_order": False, "shape": shape})
    return b.getvalue()


def _npz_members(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        return {n: z.read(n) for n in z.namelist()}


def _zip(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, b in members.items():
            z.writestr(name, b)
    return buf.getvalue()


def _seed_header(members: dict[str, bytes]) -> dict:
    return json.loads(bytes(np.load(io.BytesIO(members["header.npy"]))).decode())


def _header_npy(obj: object) -> bytes:
    raw = obj if isinstance(obj, bytes) else json.dumps(obj).encode()
    return _npy(np.frombuffer(raw, np.uint8))


def _zip_raw(entries: list[tuple[str, bytes, int, int]]) -> bytes:
    """A zip of raw-deflated members ``(name, compressed bytes, crc32, uncompressed size)`` (sizes < 4 GiB)."""
    out, central = bytearray(), bytearray()
    for name, comp, crc, size in entries:
        nm = name.encode()
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0, crc, len(comp), size, len(nm),
                               0, 0, 0, 0, 0, len(out)) + nm
        out += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0, crc, len(comp), size, len(nm), 0) + nm + comp
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(entries), len(entries), len(central), len(out), 0)
    return bytes(out + central + end)


def _deflate(b: bytes) -> bytes:
    c = zlib.compressobj(6, zlib.DEFLATED, -15)
    return c.compress(b) + c.flush()


def _bomb(members: dict[str, bytes], n_bytes: int = 2**31) -> bytes:
    """The seed's npz with ``ch0`` replaced by ``n_bytes`` of zeros (float64), deflated about 1000:1."""
    head = _npy_header((n_bytes // 8,))
    c = zlib.compressobj(9, zlib.DEFLATED, -15, 9, zlib.Z_RLE)
    block = 1 << 24
    first = c.compress(head) + c.flush(zlib.Z_FULL_FLUSH)
    zeros = bytes(block)
    tile = c.compress(zeros) + c.flush(zlib.Z_FULL_FLUSH)  # no back-reference crosses a full flush: repeatable
    comp = first + tile * (n_bytes // block) + c.flush()
    crc = zlib.crc32(head)
    for _ in range(n_bytes // block):
        crc = zlib.crc32(zeros, crc)
    entries = [(n, _deflate(b), zlib.crc32(b), len(b)) for n, b in members.items() if n != "ch0.npy"]
    return _zip_raw(entries + [("ch0.npy", comp, crc, len(head) + n_bytes)])


def _npz(spec: FormatSpec, data: bytes, rng: random.Random, what: str) -> list[Mutant]:
    m = _npz_members(data)
    hdr = _seed_header(m)
    if what == "npy_renamed":
        return [("npy_renamed", _npy(np.arange(12.0)), {})]
    if what == "huge_shape":
        return [("npz_huge_shape:ch0", _zip({**m, "ch0.npy": _npy_header((HUGE,)) + bytes(64)}), {}),
                ("npz_huge_shape:time", _zip({**m, "time.npy": _npy_header((HUGE,)) + bytes(64)}), {}),
                ("npz_huge_shape:header", _zip({**m, "header.npy": _npy_header((HUGE,), "|u1") + bytes(64)}), {})]
    if what == "bomb":
        return [("npz_bomb:2GiB zeros in ch0", _bomb(m), {})]
    if what == "pickle":
        return [("npz_pickle:object ch0", _zip({**m, "ch0.npy": _npy(np.array([{"a": 1}], dtype=object),
                                                                      allow_pickle=True)}), {})]
    if what == "bad_header":
        return [("npz_bad_header:{oops", _zip({**m, "header.npy": _header_npy(b"{oops")}), {}),
                ("npz_bad_header:list", _zip({**m, "header.npy": _header_npy([1, 2])}), {}),
                ("npz_bad_header:shape 1e11", _zip({**m, "header.npy": _header_npy(
                    {**hdr, "channels": {k: {**v, "shape": [HUGE, 3]} for k, v in hdr["channels"].items()}})}), {})]
    if what == "no_channels":
        return [("npz_no_channels", _zip({**m, "header.npy": _header_npy(
            {k: v for k, v in hdr.items() if k != "channels"})}), {})]
    out = []
    for v in (np.inf, np.nan, 1e34):
        arr = np.load(io.BytesIO(m["ch0.npy"])).copy()
        arr[4, 1] = v
        out.append((f"npz_nonfinite:{v}", _zip({**m, "ch0.npy": _npy(arr)}), {"nonfinite": not np.isnan(v)}))
    return out


def _parquet(spec: FormatSpec, data: bytes, rng: random.Random, what: str) -> list[Mutant]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(pa.BufferReader(data))
    hdr = json.loads(table.schema.metadata[b"inertia"])

    def write(t: pa.Table, header: object | None = None) -> bytes:
        if header is not None:
            t = t.replace_schema_metadata({b"inertia": header if isinstance(header, bytes)
                                           else json.dumps(header).encode()})
        sink = pa.BufferOutputStream()
        pq.write_table(t, sink)
        return sink.getvalue().to_pybytes()

    chans = hdr["channels"]
    if what == "bad_json":
        return [("pq_bad_json:{oops", write(table, b"{oops"), {}), ("pq_bad_json:list", write(table, b"[1]"), {})]
    if what == "no_channels":
        return [("pq_no_channels", write(table, {k: v for k, v in hdr.items() if k != "channels"}), {})]
    if what == "bad_dtype":
        return [(f"pq_bad_dtype:{d}", write(table, {**hdr, "channels": {k: {**v, "dtype": d}
                                                                        for k, v in chans.items()}}), {})
                for d in ("<x9", "object", 7)]
    if what == "huge_shape":
        return [("pq_huge_shape", write(table, {**hdr, "channels": {k: {**v, "shape": [HUGE, 3]}
                                                                    for k, v in chans.items()}}), {})]
    if what == "string_time":
        i = table.column_names.index("time")
        t = table.set_column(i, "time", pa.array([f"{x:.3f}" for x in table.column("time").to_pylist()]))
        return [("pq_string_time", write(t), {"invalid": True})]
    out = []
    col = next(c for c in table.column_names if c != "time")
    for v in (np.inf, np.nan, 1e34):
        vals = table.column(col).to_numpy().astype(float)
        vals[4] = v
        out.append((f"pq_nonfinite:{v}", write(table.set_column(table.column_names.index(col), col,
                                                                  pa.array(vals))), {"nonfinite": not np.isnan(v)}))
    return out


def _named(fn: Callable[..., list[Mutant]], what: str) -> Callable[[FormatSpec, bytes, random.Random], list[Mutant]]:
    return lambda spec, data, rng: fn(spec, data, rng, what)


EXTRA: dict[str, Callable[[FormatSpec, bytes, random.Random], list[Mutant]]] = {
    "nonfinite": _text_nonfinite, "huge_row": _huge_row, "huge_number": _huge_number, "crlf": _crlf,
    "bvh_huge_frames": lambda s, d, r: [("bvh_huge_frames:1e12", _sub(d, b"Frames: 4", b"Frames: 1000000000000"),
                                         {})],
    "bvh_deep": lambda s, d, r: [("bvh_deep:2000", _bvh_hierarchy(2000, True), {})],
    "bvh_wide": lambda s, d, r: [("bvh_wide:20000", _bvh_hierarchy(20000, False), {})],
    "bvh_huge_channels": lambda s, d, r: [("bvh_huge_channels:1e9", _sub(
        d, b"CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Head",
        b"CHANNELS 1000000000 Zrotation Xrotation Yrotation\n    JOINT Head"), {})],
    "bvh_zero_frame_time": lambda s, d, r: [(f"bvh_frame_time:{v.decode()}", _sub(d, b"Frame Time: 0.0333333",
                                                                                  b"Frame Time: " + v),
                                             {"invalid": True})
                                            for v in (b"0", b"nan", b"-1")],
    "mat_nonfinite": _named(_mat, "nonfinite"), "mat_bad_rate": _named(_mat, "bad_rate"),
    "c3d_huge_counts": _named(_c3d, "huge_counts"), "c3d_nonfinite": _named(_c3d, "nonfinite"),
    "xdf_huge_channels": _named(_xdf, "huge_channels"), "xdf_bad_rate": _named(_xdf, "bad_rate"),
    "xdf_nonfinite": _named(_xdf, "nonfinite"), "xdf_huge_count": _named(_xdf, "huge_count"),
    "npy_renamed": _named(_npz, "npy_renamed"), "npz_huge_shape": _named(_npz, "huge_shape"),
    "npz_bomb": _named(_npz, "bomb"), "npz_pickle": _named(_npz, "pickle"),
    "npz_bad_header": _named(_npz, "bad_header"), "npz_no_channels": _named(_npz, "no_channels"),
    "npz_nonfinite": _named(_npz, "nonfinite"),
    "pq_bad_json": _named(_parquet, "bad_json"), "pq_no_channels": _named(_parquet, "no_channels"),
    "pq_bad_dtype": _named(_parquet, "bad_dtype"), "pq_string_time": _named(_parquet, "string_time"),
    "pq_huge_shape": _named(_parquet, "huge_shape"), "pq_nonfinite": _named(_parquet, "nonfinite"),
}


def _rng(seed: int, fmt: str, tag: str) -> random.Random:
    return random.Random(f"{seed}/{fmt}/{tag}")  # str seeds hash with sha512: the same on every run and machine


def cases(spec: FormatSpec, seed: int, n: int, *, seed_files: Files | None = None) -> list[Case]:
    """The cases of one format: every structured case, then random ones until there are at least ``n``."""
    files = seed_files if seed_files is not None else spec.build()
    data = files[spec.main]
    mutants = _structured(data, _rng(seed, spec.name, "structured"))
    for name in spec.extra:
        mutants += EXTRA[name](spec, data, _rng(seed, spec.name, name))
    i = n_fixed = len(mutants)
    while len(mutants) + 2 < n:
        label, new = _random_ops(data, _rng(seed, spec.name, f"random{i}"), spec.text)
        mutants.append((label, new, {}))
        i += 1
    # after the fixed cases, two that are not files at all: a FIFO with no writer, a link to an endless device
    mutants[n_fixed:n_fixed] = [(f"special:{sp}", data, {"special": sp}) for sp in ("fifo", "zero")]
    return [Case(f"{spec.name}:{k:03d}", spec.name, label, spec.main, {**files, spec.main: new},
                 preserving=flags.get("preserving", False), nonfinite=flags.get("nonfinite", False),
                 invalid=flags.get("invalid", False), special=flags.get("special"))
            for k, (label, new, flags) in enumerate(mutants)]


def case_by_id(spec: FormatSpec, seed: int, case_id: str) -> Case:
    """The case ``"<format>:<index>"`` (as in the report) of ``spec`` for ``seed``."""
    k = int(case_id.rsplit(":", 1)[1])
    return cases(spec, seed, k + 1)[k]
