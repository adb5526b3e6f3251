"""UJIIndoorLoc WiFi fingerprints (Torres-Sospedra et al., IPIN 2014; UCI dataset 310).

Layout: ``trainingData.csv`` / ``validationData.csv``, one header line then one comma-separated row per
fingerprint: ``WAP001 .. WAP520`` (RSSI in dBm, ``100`` = access point not heard), ``LONGITUDE``,
``LATITUDE`` (metres, EPSG:3857 web-Mercator easting/northing), ``FLOOR``, ``BUILDINGID``, ``SPACEID``,
``RELATIVEPOSITION`` (1 inside, 2 outside in front of the door), ``USERID``, ``PHONEID``, ``TIMESTAMP`` (UNIX s).
Not a time series: the reader returns a :class:`FingerprintTable`, not a stream.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import FileFormatError
from inertia.core.results import ResultMixin
from inertia.io._checks import check_samples
from inertia.io._quirks import Quirks
from inertia.io._text import header_fields, parse_numeric, read_text, require_integral, sniff_text, split_header

__all__ = ["NOT_HEARD", "FingerprintTable", "can_read", "read_ujiindoorloc"]

NOT_HEARD = 100
"""The RSSI code of the files for "access point not heard" (becomes NaN)."""

_TAIL = ("LONGITUDE", "LATITUDE", "FLOOR", "BUILDINGID", "SPACEID", "RELATIVEPOSITION", "USERID", "PHONEID",
         "TIMESTAMP")
_INT_FIELDS = ("floor", "building", "space", "relative_position", "user", "phone", "timestamp")


@dataclass(frozen=True, eq=False)
class FingerprintTable(ResultMixin):
    """WiFi fingerprints: one row per measurement.

    Attributes
    ----------
    rssi : ``(n, n_waps)`` float, dBm; NaN where the access point was not heard (code 100 in the file).
    longitude, latitude : ``(n,)`` float, metres (web-Mercator easting / northing, as in the file).
    floor, building, space, relative_position, user, phone : ``(n,)`` int64 (as in the file; 0 in the
        validation file's space/relative_position/user, which that file does not record).
    timestamp : ``(n,)`` int64, UNIX time (s).
    wap_names : column names of ``rssi`` (``"WAP001"`` ...).
    metadata : source, format, counts and notes.
    """

    rssi: NDArray[np.float64]
    longitude: NDArray[np.float64]
    latitude: NDArray[np.float64]
    floor: NDArray[np.int64]
    building: NDArray[np.int64]
    space: NDArray[np.int64]
    relative_position: NDArray[np.int64]
    user: NDArray[np.int64]
    phone: NDArray[np.int64]
    timestamp: NDArray[np.int64]
    wap_names: tuple[str, ...]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.rssi.shape[0])

    @property
    def n_waps(self) -> int:
        return int(self.rssi.shape[1])

    @property
    def heard(self) -> NDArray[np.bool_]:
        """``(n, n_waps)`` mask: True where the access point was heard."""
        return np.isfinite(self.rssi)

    @property
    def position(self) -> NDArray[np.float64]:
        """``(n, 2)`` longitude, latitude (m)."""
        return np.column_stack([self.longitude, self.latitude])

    def subset(self, index: Any) -> FingerprintTable:
        """Rows selected by a slice, an integer index array or a boolean mask."""
        kw = {f: getattr(self, f)[index] for f in ("rssi", "longitude", "latitude", *_INT_FIELDS)}
        return FingerprintTable(**kw, wap_names=self.wap_names, metadata=dict(self.metadata))

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable counts (rows, access points, buildings, floors, rows hearing no access point)."""
        return {
            "rows": len(self),
            "waps": self.n_waps,
            "buildings": sorted(int(b) for b in np.unique(self.building)),
            "floors": sorted(int(f) for f in np.unique(self.floor)),
            "rows_without_any_wap": int((~self.heard.any(axis=1)).sum()),
            "source": self.metadata.get("source"),
        }


def can_read(path: Path) -> bool:
    """True for a CSV whose header starts with ``WAP001`` and contains ``LONGITUDE``. Never raises."""
    try:
        head = sniff_text(path, 8192)
        if not head:
            return False
        return head.startswith("WAP001,") and "LONGITUDE" in head
    except Exception:
        return False


def read_ujiindoorloc(path: str | PathLike[str]) -> FingerprintTable:
    """Read ``trainingData.csv`` or ``validationData.csv`` into a :class:`FingerprintTable`.

    The header must be ``WAP001 .. WAPnnn`` (consecutive, any count: 520 in the data set) followed by the nine
    fields ``LONGITUDE .. TIMESTAMP``. RSSI must be ``<= 0`` dBm or ``100`` (not heard, -> NaN); the integer
    fields must hold integers. Errors (:class:`FileFormatError`) name the file, line and field.
    """
    p = Path(path)
    text = read_text(p)
    (header,), body = split_header(text, 1)
    names = header_fields(header, ",")
    n_waps = len(names) - len(_TAIL)
    expected = [f"WAP{i:03d}" for i in range(1, n_waps + 1)] + list(_TAIL)
    if n_waps < 1 or names != expected:
        bad = next((j for j, (a, b) in enumerate(zip(names, expected, strict=False)) if a != b),
                   min(len(names), len(expected)))
        found = names[bad] if bad < len(names) else "(end of header)"
        want = expected[bad] if 0 <= bad < len(expected) and n_waps >= 1 else "WAP001..WAPnnn then " + ",".join(_TAIL)
        raise FileFormatError(p, f"unexpected header field {found!r}; expected {want!r}", line=1,
                              field=f"column {bad + 1}")
    data = parse_numeric(p, body, delimiter=",", n_columns=len(names), names=names, first_line=2)
    rssi = data[:, :n_waps]
    ok = (rssi <= 0) | (rssi == NOT_HEARD)
    if not ok.all():
        r, c = (int(v) for v in np.argwhere(~ok)[0])
        raise FileFormatError(p, f"RSSI {rssi[r, c]} is neither <= 0 dBm nor {NOT_HEARD} (not heard)",
                              line=2 + r, field=names[c])
    rssi = np.where(rssi == NOT_HEARD, np.nan, rssi)
    check_samples(p, "RSSI", rssi, "dBm", missing=True, first_line=2)  # NaN: not heard
    rest = data[:, n_waps:]
    lon, lat = rest[:, 0], rest[:, 1]
    if not (np.isfinite(lon).all() and np.isfinite(lat).all()):
        r = int(np.flatnonzero(~(np.isfinite(lon) & np.isfinite(lat)))[0])
        raise FileFormatError(p, "expected a finite position (m)", line=2 + r,
                              field="LONGITUDE" if not np.isfinite(lon[r]) else "LATITUDE")
    for nm, v in (("LONGITUDE", lon), ("LATITUDE", lat)):
        check_samples(p, nm, v, "m", first_line=2)
    require_integral(p, rest[:, 2:], first_line=2, names=names, columns=range(n_waps + 2, len(names)))
    ints = rest[:, 2:].astype(np.int64)
    no_wap = int((~np.isfinite(rssi)).all(axis=1).sum())
    meta: dict[str, Any] = {"source": str(p), "format": "ujiindoorloc", "dataset": "ujiindoorloc",
                            "rows": int(data.shape[0]), "waps": n_waps, "rows_without_any_wap": no_wap}
    quirks = Quirks(p)  # facts of the data set, documented in its description: recorded, not warned
    if no_wap:
        quirks.note(f"{no_wap} rows hear no access point at all (every RSSI is {NOT_HEARD}); kept", warn=False)
    zero_cols = [nm for nm, j in (("SPACEID", 2), ("RELATIVEPOSITION", 3), ("USERID", 4)) if not ints[:, j].any()]
    if zero_cols and data.shape[0]:
        quirks.note(f"{', '.join(zero_cols)} are 0 in every row (not recorded in this file); kept as 0", warn=False)
    meta["quirks"] = quirks.as_metadata()
    cols = {f: np.ascontiguousarray(ints[:, k]) for k, f in enumerate(_INT_FIELDS)}
    return FingerprintTable(rssi=rssi, longitude=lon.copy(), latitude=lat.copy(), **cols,
                            wap_names=tuple(names[:n_waps]), metadata=meta)
