"""The reader value policy beyond the first pass: declared rates, channels without a physical unit, BVH channels.

Every reader refuses a declared sampling rate outside ``core.units.RATE_RANGE_HZ`` and a value beyond what its
channel can be, naming the file, the field and (for text) the line.
"""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import FileFormatError
from inertia.core.units import RATE_RANGE_HZ, physical_limit
from inertia.io._checks import check_rate, check_samples
from inertia.io.bvh import read_bvh
from inertia.io.open import open_recording
from tests.io.test_bvh import THREE_CH


@pytest.mark.parametrize("rate", [0.0, -5.0, 1e-300, 1e300, np.inf, np.nan, 2e7])
def test_check_rate_refuses_impossible_rates(rate):
    with pytest.raises(FileFormatError, match=r"f, field 'sampling_rate'") as info:
        check_rate("f", "sampling_rate", rate)
    assert info.value.field == "sampling_rate"


@pytest.mark.parametrize("rate", [1e-6, 0.5, 25.0, 285.714, 44_100.0, 1e7])
def test_check_rate_keeps_real_rates(rate):
    assert check_rate("f", "sampling_rate", rate) == rate
    assert RATE_RANGE_HZ[0] <= rate <= RATE_RANGE_HZ[1]


def test_channels_without_a_physical_unit_are_bounded_too():
    assert physical_limit("a.u.") == physical_limit("1") == 1e15
    assert check_samples("f", "imu.mag", np.full((4, 3), 4e9), "a.u.") == 0  # a 32-bit raw count
    for unit in ("a.u.", "1"):
        with pytest.raises(FileFormatError, match=r"sample 2, component 1 is 1e\+34 .*beyond") as info:
            check_samples("f", "imu.mag", np.array([[0.8, 0.1, 0.2]] * 2 + [[0.8, 1e34, 0.2]]), unit)
        assert info.value.field == "imu.mag"


def _bvh(tmp_path, text, name="walk.bvh"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(("frame", "col", "value", "field"), [
    (2, 3, "1e34", "Hips.Zrotation"),      # a rotation (deg)
    (1, 1, "-3e12", "Hips.Yposition"),     # a position (the file's length unit)
    (3, 14, "9.9e8", "LeftUpLeg.Yrotation"),
])
def test_bvh_values_beyond_physical_refused_with_line(tmp_path, frame, col, value, field):
    lines = THREE_CH.splitlines()
    first = lines.index("Frame Time: 0.0333333") + 1  # 0-based index of frame 1's line
    toks = lines[first + frame - 1].split()
    toks[col] = value
    lines[first + frame - 1] = " ".join(toks)
    with pytest.raises(FileFormatError, match="beyond what a BVH channel can physically be") as info:
        read_bvh(_bvh(tmp_path, "\n".join(lines) + "\n"))
    assert info.value.field == field and info.value.line == first + frame


def test_bvh_large_but_real_values_read(tmp_path):
    text = THREE_CH.replace("2 91 0 20 0 0 10", "2 91 0 20 0 0 7200")  # 20 turns of an unwrapped angle
    assert read_bvh(_bvh(tmp_path, text)).frames[2, 6] == 7200


@pytest.mark.parametrize("frame_time", ["1e-300", "1e-12", "2e7"])
def test_bvh_frame_time_outside_rates_refused(tmp_path, frame_time):
    with pytest.raises(FileFormatError, match="sampling rate") as info:
        read_bvh(_bvh(tmp_path, THREE_CH.replace("Frame Time: 0.0333333", f"Frame Time: {frame_time}")))
    assert info.value.field == "Frame Time"


def test_broad_rate_outside_refused(tmp_path):
    from tests.io.test_broad import _write

    for k, rate in enumerate((1e300, 1e-9)):
        with pytest.raises(FileFormatError, match="sampling rate") as info:
            open_recording(_write(tmp_path, f"0{k}_undisturbed_x.mat", sampling_rate=np.array([[rate]])))
        assert info.value.field == "sampling_rate"


def test_xdf_nominal_rate_outside_refused(tmp_path):
    pytest.importorskip("pyxdf")
    from tests.io.test_reliability import _xdf

    for k, srate in enumerate((1e300, 1e-9)):
        p = tmp_path / f"r{k}.xdf"
        p.write_bytes(_xdf([[1.0, 2.0, 3.0]] * 4, srate=srate))
        with pytest.raises(FileFormatError, match="nominal_srate"):
            open_recording(p)
