"""What makes a plug-in's episodes differ on one seed, and how
``harness check-plugin`` tells.

The harness promises the same rows from the same root seed on every
executor and on replay. A plug-in keeps that promise when it draws only from
the episode's named streams (``ctx.streams.rng(role)``), reads time only
from the ``t_s`` it is given, and clears in ``reset(ctx)`` what an episode
left. Gymnasium's environment checker asks the same of an environment
(reset with a seed twice, the same observations). Here ``watching`` wraps a
plug-in instance's methods for one episode and collects its *habits*: a call
that moved numpy's or Python's global random state, or read the host's
clock; ``problem`` compares the rows of one seed flown by two fresh
instances and by one instance twice.
"""

from __future__ import annotations

import contextlib
import datetime
import functools
import random
import sys
import time

import numpy as np

from harness.campaign import store
from harness.episode.result import comparable

#: The host clocks a seeded stack must not steer by (wall, monotonic and CPU time).
_CLOCKS = {fn: f"time.{fn.__name__}" for fn in (
    time.time, time.time_ns, time.perf_counter, time.perf_counter_ns, time.monotonic, time.monotonic_ns,
    time.process_time, time.process_time_ns, time.thread_time, time.thread_time_ns)}
_CLOCKS.update({datetime.datetime.now: "datetime.now", datetime.datetime.utcnow: "datetime.utcnow",
                datetime.date.today: "date.today"})
NUMPY_GLOBAL = "drew from numpy's global random state (np.random.*)"
PYTHON_GLOBAL = "drew from Python's global random state (random.*)"


def _reads_clock(habits: set[str]):
    """A profile function (sys.setprofile) that names each host clock a call reads."""
    def profile(frame, event, arg):
        if event == "c_call":
            try:
                name = _CLOCKS.get(arg)
            except TypeError:  # an unhashable callable
                name = None
            if name is not None:
                habits.add(f"read the host's clock ({name})")
    return profile


def _watched(fn, habits: set[str]):
    """``fn`` that adds to ``habits`` what each of its calls did."""
    @functools.wraps(fn)
    def call(*args, **kwargs):
        np_key, np_pos = _numpy_global_state()
        py_state = random.getstate()
        previous = sys.getprofile()
        sys.setprofile(_reads_clock(habits))
        try:
            return fn(*args, **kwargs)
        finally:
            sys.setprofile(previous)
            key, pos = _numpy_global_state()
            if pos != np_pos or not np.array_equal(key, np_key):
                habits.add(NUMPY_GLOBAL)
            if random.getstate() != py_state:
                habits.add(PYTHON_GLOBAL)
    return call


def _numpy_global_state() -> tuple[np.ndarray, int]:
    state = np.random.get_state(legacy=False)["state"]
    return np.array(state["key"]), int(state["pos"])


@contextlib.contextmanager
def watching(obj, methods: tuple[str, ...]):
    """Within the block, ``obj``'s ``methods`` (those it has) are wrapped;
    yields the set of habits they showed. The instance is as it was after."""
    habits: set[str] = set()
    wrapped = []
    for name in methods:
        fn = getattr(obj, name, None)
        if not callable(fn):
            continue
        own = name in getattr(obj, "__dict__", {})
        try:
            setattr(obj, name, _watched(fn, habits))
        except (AttributeError, TypeError):  # __slots__ or a read-only attribute: not watched
            continue
        wrapped.append((name, own, fn))
    try:
        yield habits
    finally:
        for name, own, fn in wrapped:
            if own:
                setattr(obj, name, fn)
            else:
                delattr(obj, name)


def differing_columns(a: dict, b: dict) -> list[str]:
    """The columns of two rows that differ, timing columns aside (NaN equals NaN)."""
    return store.differing_columns(comparable(a), comparable(b))


def _listed(columns: list[str]) -> str:
    return ", ".join(columns[:6]) + (f" and {len(columns) - 6} more" if len(columns) > 6 else "")


def problem(fresh: dict, fresh_again: dict, reused: dict) -> str | None:
    """What is wrong with a plug-in's determinism, from the rows of one seed
    flown by a fresh instance, another fresh instance, and that second
    instance again; None where all three agree."""
    d = differing_columns(fresh, fresh_again)
    if d:
        return ("is not deterministic: two fresh instances flew the same seed to different rows "
                f"({_listed(d)})")
    d = differing_columns(fresh_again, reused)
    if d:
        return ("keeps state across episodes: one instance flew the same seed twice to different rows "
                f"({_listed(d)}) where two fresh instances agreed; its reset(ctx) must clear what an episode leaves")
    return None


def habits_sentence(habits: set[str]) -> str:
    """The habits behind a problem, as a sentence to append ('' for none)."""
    if not habits:
        return ""
    return (". Its calls " + "; ".join(sorted(habits)) + ": draw from the episode's named stream "
            "(ctx.streams.rng(role)) and steer by the t_s it is given")
