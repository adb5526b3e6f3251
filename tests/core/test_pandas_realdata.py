"""Every real dataset's streams round-trip exactly through pandas and xarray (issue 14: done when).

One test per dataset of the registry, on its first and last item (skipped with the reason when the dataset or
its items are absent from the data home, or when its items are no streams).
"""

from __future__ import annotations

import warnings

import pytest

from inertia import SensorStream
from inertia.core.xarray import stream_from_xarray
from inertia.datasets import REGISTRY, items, load_item
from tests.conftest import data_home, dataset_dir

NOT_STREAMS = {"ujiindoorloc": "its items are Wi-Fi fingerprint tables (FingerprintTable), not sensor streams"}


def _streams(name: str) -> list[SensorStream]:
    dataset_dir(name)
    found = items(name, data_home())
    if not found:
        pytest.skip(f"dataset {name!r} has no items in the data home {data_home()} (only its metadata is laid out)")
    picked = [found[0], found[-1]] if len(found) > 1 else found
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the readers' quirk warnings are their tests' business
        for it in picked:
            obj = load_item(it)
            out.append(obj if isinstance(obj, SensorStream) else obj.to_stream())  # Bandai: a Motion
    return out


@pytest.mark.realdata
@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_real_streams_round_trip_exactly(name):
    if name in NOT_STREAMS:
        pytest.skip(f"{name}: {NOT_STREAMS[name]}")
    for s in _streams(name):
        df = s.to_pandas()
        assert df.shape == (s.n, sum(ch.width for ch in s.channels.values()))
        back = SensorStream.from_pandas(df)
        assert back.equals(s), f"{name}: {s.metadata.get('source')} differs after to_pandas/from_pandas"
        assert back.rate == s.rate
        assert stream_from_xarray(s.to_xarray()).equals(s), f"{name}: {s.metadata.get('source')} (xarray)"
