"""Evaluations of the activity classifier on the datasets of the data home (the only place importing datasets)."""
