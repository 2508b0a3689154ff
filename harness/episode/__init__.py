"""One landing episode: its spec, its closed loop, its result row and its pictures.

spec.py       EpisodeSpec: everything that defines one landing (and StartSpec)
loop.py       run_episode: build the episode, step the loop, score the flight
result.py     the result row (EpisodeRow: one field per column) and its columns
telemetry.py  the telemetry schema (columns, units, dtypes) and its recorder
media.py      the overlay drawer and the episode's video and trajectory plot
cli.py        ``harness run`` (one episode, or the replay of a stored one)
bench.py      ``harness bench episode`` (real-time factor and the loop's stage times)

See docs/architecture.md for the loop and its contracts.
"""
