"""The neighbour searches by name, for the CLI and result files: ``exact`` (part 1's float64 path,
:class:`~inertia.reconstruct._search.ExhaustiveSearch`), ``fast`` (the compiled exact search,
:class:`~inertia.reconstruct._fast.FastSearch`; the float64 path when numba is absent), ``approx`` (FAISS candidates
re-ranked with a bound, :class:`~inertia.reconstruct.approx.ApproxSearch`)."""

from __future__ import annotations

from inertia.core.errors import ValidationError
from inertia.reconstruct._fast import FastSearch
from inertia.reconstruct._search import ExhaustiveSearch, NeighbourSearch

__all__ = ["SEARCHES", "search_named"]

SEARCHES = ("fast", "exact", "approx")


def search_named(name: str, *, threads: int | None = None) -> NeighbourSearch:
    """The search called ``name`` (one of :data:`SEARCHES`)."""
    if name == "fast":
        return FastSearch(threads=threads)
    if name == "exact":
        return ExhaustiveSearch()
    if name == "approx":
        from inertia.reconstruct.approx import ApproxSearch, have_faiss

        if not have_faiss():
            raise ValidationError("--search approx needs faiss: pip install 'inertia[ann]'")
        return ApproxSearch(threads=threads)
    raise ValidationError(f"unknown search {name!r}: expected one of {', '.join(SEARCHES)}")
