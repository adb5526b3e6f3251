"""Datasets: the data home (``$INERTIA_DATA``), the registry of known datasets, their loaders, fetch and verify.

>>> from inertia.datasets import iter_dsads, verify
>>> report = verify("dsads")                       # manifest, counts, shared subset or full original
>>> for stream in iter_dsads(activity=9, subject=1):  # SensorStreams via inertia.io.dsads
...     ...

See docs/datasets.md.
"""

from inertia.datasets import loaders as _loaders
from inertia.datasets.bandai import parse_bandai_name, read_bandai_motion
from inertia.datasets.fetch import FetchProgress, FetchResult, fetch, resolve_urls
from inertia.datasets.home import DATA_HOME_ENV, data_home, dataset_path, present_datasets
from inertia.datasets.layout import Item, count_items, list_items
from inertia.datasets.loaders import *  # noqa: F403  (items, load_item, iter_<dataset>: see loaders.__all__)
from inertia.datasets.registry import REGISTRY, DatasetSpec, LayoutRule, Source, Variant, get, names
from inertia.datasets.verify import (
    DatasetReport,
    UserFileCheck,
    VerifyReport,
    verify,
    verify_dataset,
    verify_opportunity_dat,
)

__all__ = [  # the loaders' names are spliced in at the end
    "DATA_HOME_ENV",
    "REGISTRY",
    "DatasetReport",
    "DatasetSpec",
    "FetchProgress",
    "FetchResult",
    "Item",
    "LayoutRule",
    "Source",
    "UserFileCheck",
    "Variant",
    "VerifyReport",
    "count_items",
    "data_home",
    "dataset_path",
    "fetch",
    "get",
    "list_items",
    "names",
    "parse_bandai_name",
    "present_datasets",
    "read_bandai_motion",
    "resolve_urls",
    "verify",
    "verify_dataset",
    "verify_opportunity_dat",
    *_loaders.__all__,
]
