"""External activity classifiers run on inertia's data, for comparison with the thesis's classifier."""
