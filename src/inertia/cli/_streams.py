"""Options and checks shared by commands that read a stream: ``--resample HZ`` for a command that needs a regular one.

A command whose library call needs a regular stream (``SensorStream.rate`` set) takes ``resample: ResampleOpt =
None`` and passes what it read through :func:`regular` before the call, so that an irregular file gets a message
naming the flag instead of the library's.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from inertia.cli.console import positive_hz
from inertia.core.errors import ValidationError

if TYPE_CHECKING:
    from inertia.core.stream import SensorStream

ResampleOpt = Annotated[float | None, typer.Option(
    "--resample", metavar="HZ", callback=positive_hz,
    help="Resample to HZ first (linear; quaternions by slerp, labels and masks hold the previous sample): needed "
         "for a recording with irregular time stamps.")]


def regular(stream: SensorStream, resample_hz: float | None, file: Path | str) -> SensorStream:
    """``stream`` on a regular time grid (rate in Hz) for a command that needs one.

    Resampled to ``resample_hz`` when given (``--resample HZ``); else returned as it is when it is regular.
    Raises :class:`~inertia.core.errors.ValidationError` naming ``file`` and ``--resample`` when it is irregular
    and no rate was given.
    """
    if resample_hz is not None:
        try:
            return stream.resample(resample_hz)
        except ValidationError as exc:
            raise ValidationError(f"{file}: --resample {resample_hz:g}: {exc}") from None
    if stream.rate is not None:
        return stream
    span = float(stream.time[-1] - stream.time[0]) if stream.n > 1 else 0.0
    mean = f"about {(stream.n - 1) / span:.4g} Hz on average" if span > 0 else "no rate"
    hint = f" (e.g. --resample {max(round((stream.n - 1) / span), 1)})" if span > 0 else ""
    raise ValidationError(f"{file}: its time stamps are irregular ({mean}) and this command needs a regular "
                          f"stream: add --resample HZ{hint}")
