"""Failure search: an adaptive search of a campaign's parameter space for the
episodes with the lowest robustness margin, and the shrinking of each failure
found toward the campaign's nominal values (``harness search``)."""
