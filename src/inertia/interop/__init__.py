"""The ecosystem's data structures: pandas DataFrames, xarray Datasets and gaitmap's sensor-data layout.

The stream's own conversions live in :mod:`inertia.core` (``SensorStream.to_pandas``/``from_pandas``/``to_xarray``,
``Windows.to_pandas``: :mod:`inertia.core.pandas`, :mod:`inertia.core.xarray`) and are re-exported here beside the
converters to other libraries' layouts, which stand on core (:mod:`inertia.interop.gaitmap`). pandas and xarray are
imported when a conversion is called (``pip install 'inertia[pandas]'``). See docs/interop.md.
"""

from inertia.core.pandas import column_units, stream_from_pandas, stream_to_pandas, windows_to_pandas
from inertia.core.xarray import stream_from_xarray, stream_to_xarray
from inertia.interop.gaitmap import from_gaitmap, to_gaitmap

__all__ = ["column_units", "from_gaitmap", "stream_from_pandas", "stream_from_xarray", "stream_to_pandas",
           "stream_to_xarray", "to_gaitmap", "windows_to_pandas"]
