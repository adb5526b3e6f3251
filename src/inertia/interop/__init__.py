"""The ecosystem's data structures: pandas DataFrames, xarray Datasets and gaitmap's sensor-data layout.

Stands on :mod:`inertia.core` only. pandas and xarray are imported when a conversion is called (``pip install
'inertia[pandas]'``), so importing this package costs nothing. See docs/interop.md.
"""

from inertia.interop.gaitmap import from_gaitmap, to_gaitmap
from inertia.core.pandas import column_units, stream_from_pandas, stream_to_pandas, windows_to_pandas
from inertia.core.xarray import stream_from_xarray, stream_to_xarray

__all__ = ["column_units", "from_gaitmap", "stream_from_pandas", "stream_from_xarray", "stream_to_pandas",
           "stream_to_xarray", "to_gaitmap", "windows_to_pandas"]
