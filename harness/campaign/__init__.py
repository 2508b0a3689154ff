"""Campaigns: a spec of conditions and seeds, its cells and episodes, flown on a process pool or a Dask cluster into an atomic run store."""
