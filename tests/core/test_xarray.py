"""SensorStream -> xarray.Dataset (core.xarray): the layout, and an exact way back."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia import Channel, SensorStream, ValidationError
from inertia.core.xarray import component_dim, stream_from_xarray
from tests.core.test_pandas import _stream


def test_layout_variables_dims_and_attrs():
    s = _stream()
    ds = s.to_xarray()
    assert list(ds.data_vars) == s.channel_names
    assert ds["thigh.acc"].dims == ("time_s", "component")
    assert ds["thigh.gyr"].dims == ("time_s", "component")  # x, y, z channels share one dim
    assert ds["thigh.quat"].dims == ("time_s", "component_wxyz")
    assert ds["trial.phase"].dims == ("time_s",) and ds["trial.phase"].dtype == np.int64
    assert ds["trial.moving"].dtype == np.bool_
    assert list(ds["component_wxyz"].values) == ["w", "x", "y", "z"]
    assert ds["thigh.gyr"].attrs == {"units": "deg/s", "frame": "sensor", "kind": "gyr"}
    assert ds["thigh.quat"].attrs["frame"] == "world" and ds["time_s"].attrs["units"] == "s"
    np.testing.assert_array_equal(ds["thigh.acc"].sel(component="y").values, s["thigh.acc"][:, 1])
    assert ds.attrs["rate_hz"] == 100.0
    assert json.loads(ds.attrs["inertia"])["channels"]["thigh.acc"]["unit"] == "g"


@pytest.mark.parametrize("rate", [100.0, None])
def test_round_trip_is_exact(rate):
    s = _stream(rate=rate)
    ds = s.to_xarray()
    assert ("rate_hz" in ds.attrs) == (rate is not None)
    assert stream_from_xarray(ds).equals(s)


def test_component_sets_sharing_a_dim_name_get_dims_of_their_own():
    n = 5
    s = SensorStream.regular(10.0, {"a.other": Channel(np.zeros((n, 2)), components=("a", "b")),
                                    "b.other": Channel(np.ones((n, 1)), components=("ab",)),
                                    "c.other": Channel(np.ones((n, 2)), components=("a", "b"))})
    assert component_dim(("a", "b")) == component_dim(("ab",)) == "component_ab"
    ds = s.to_xarray()
    assert ds["a.other"].dims[1] == ds["c.other"].dims[1] == "component_ab"
    assert ds["b.other"].dims[1] == "b.other.component"
    assert stream_from_xarray(ds).equals(s)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda ds: ds.attrs.pop("inertia"), r"no attrs\['inertia'\] JSON header"),
    (lambda ds: ds.attrs.update(inertia="{not json"), r"Dataset.attrs\['inertia'\]"),
    (lambda ds: ds.__delitem__("thigh.gyr"), r"variable 'thigh.gyr' is missing"),
])
def test_a_damaged_dataset_is_a_validation_error(edit, match):
    ds = _stream().to_xarray()
    edit(ds)
    with pytest.raises(ValidationError, match=match):
        stream_from_xarray(ds)
