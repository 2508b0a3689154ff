"""One landing episode: its spec, its closed loop, its result row and its pictures.

spec.py       EpisodeSpec: everything that defines one landing (and StartSpec)
loop.py       run_episode: build the episode, step the loop, score the flight
build.py      build_episode: the scene, the site's priors, the flight, a typed BuiltEpisode
stack.py      the stack under test as the loop sees it: plug-ins or an external stack, one adapter
contract.py   the call wrapper of the stack under test (StackFault) and the checks of what it returns
perception_step.py  camera -> detector -> what reaches the estimator (latency, frame policy, faults)
end_rules.py  after each control step, one EpisodeEnd: go on, landed, or an Outcome
score.py      the row's outcome, verdict, landing, perception and navigation columns
timing.py     the host's wall time per stage of the loop and its counted clock reads
result.py     the result row (EpisodeRow: one field per column) and its columns
telemetry.py  the telemetry schema (columns, units, dtypes) and its recorder
media.py      the overlay drawer and the episode's video and trajectory plot
cli.py        ``harness run`` (one episode, or the replay of a stored one)
bench.py      ``harness bench episode`` (real-time factor and the loop's stage times)

See docs/architecture.md for the loop and its contracts.
"""
