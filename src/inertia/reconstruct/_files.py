"""The format and version check shared by the package's file readers (shape database, peer model)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from inertia.core.errors import FileFormatError


def check_header(path: Path, head: Any, fmt: str, version: int, what: str) -> None:
    """Raise :class:`FileFormatError` naming ``path`` unless ``head`` is a dict of format ``fmt`` and ``version``.

    ``what`` names the file kind in the messages, e.g. ``"shape database"``."""
    if not isinstance(head, dict) or head.get("format") != fmt:
        raise FileFormatError(path, f"not a {what} (format {fmt!r} expected)", field="format")
    if head.get("version") != version:
        raise FileFormatError(path, f"{what} version {head.get('version')!r} is not supported (this inertia reads "
                                    f"version {version})", field="version")
