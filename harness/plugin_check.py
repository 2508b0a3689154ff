"""``harness check-plugin module:Class``: fly a plug-in through a short episode
and say in plain words what, if anything, is wrong with it.

The role (detector, estimator or controller) is read from the class: its
base class (harness.plugins.DetectorBase ...) or the method it defines
(``detect``, ``update``, ``step``). The other two roles are the built-ins
(a detector flies with the Kalman filter and the paper's controller; an
estimator with the oracle and the paper's controller; a controller with the
oracle and the Kalman filter), from CHECK_ALT_M above the pad in calm air,
for at most CHECK_TIMEOUT_S of simulated time: long enough to exercise
reset, many frames and the descent, short enough to run in seconds. It
flies that episode three times, by two fresh instances and by the second one
again, and fails a plug-in whose rows differ, naming what its calls did that
a seeded stack must not (harness/determinism.py).
"""

from __future__ import annotations

import json

import click

from harness import determinism, plugins
from harness.config import ConfigError
from harness.errors import HarnessError
from harness.types import Outcome

#: Chosen here: a start low enough that a working stack lands within the
#: time limit, high enough that the pad is seen whole first.
CHECK_ALT_M = 4.0
CHECK_TIMEOUT_S = 40.0
PARTNERS = {"detector": {"estimator": "kalman", "controller": "paper"},
            "estimator": {"detector": "oracle", "controller": "paper"},
            "controller": {"detector": "oracle", "estimator": "kalman"}}


#: The methods of each role that the episode calls (harness.plugins), watched for habits.
ROLE_METHODS = {"detector": ("reset", "detect"), "estimator": ("reset", "update"), "controller": ("reset", "step")}


class PluginProblem(HarnessError):
    """The plug-in ran but is broken: exit 1 (bad input is exit 2)."""

    exit_code = 1


def role_of(cls: type) -> str:
    """detector / estimator / controller, from the base class or the methods."""
    for role, base in (("detector", plugins.DetectorBase), ("estimator", plugins.EstimatorBase),
                       ("controller", plugins.ControllerBase)):
        if issubclass(cls, base):
            return role
    found = [role for role, m in (("detector", "detect"), ("estimator", "update"), ("controller", "step"))
             if callable(getattr(cls, m, None))]
    if len(found) != 1:
        raise ConfigError("check-plugin", cls.__name__, "cannot tell its role: subclass DetectorBase, EstimatorBase "
                                                        "or ControllerBase (harness.plugins), or define exactly one "
                                                        "of detect(), update(), step()")
    return found[0]


def _resolve(target: str) -> tuple[str, type]:
    if ":" not in target:
        raise ConfigError("check-plugin", target, "expected an import path 'package.module:ClassName'")
    mod, _, name = target.partition(":")
    import importlib

    try:
        cls = getattr(importlib.import_module(mod), name)
    except Exception as e:  # the user's import error, in their words
        raise ConfigError("check-plugin", target, f"cannot import: {type(e).__name__}: {e}") from None
    return role_of(cls), cls


def check_plugin(target: str, options: dict | None = None, site: str = "L3", seed: int = 1) -> tuple[str, dict]:
    """(role, the first episode's row) after flying ``target``; raises ConfigError for
    bad input and PluginProblem (with the words of the fault) for a broken plug-in.

    Three episodes of one seed, as Gymnasium's environment checker asks of
    an environment (harness/determinism.py): a fresh instance, a second fresh
    instance, and that second instance again. The same seed must give the
    same row (timing columns aside) each time; where it does not, the fault
    is named with what the plug-in's calls did that a seeded stack must not
    (numpy's or Python's global random state, the host's clock)."""
    from harness.episode.spec import EpisodeSpec, StartSpec

    role, _ = _resolve(target)
    fresh = plugins.build(role, target, options, source="check-plugin", path=role)  # options validated
    roles = {role: target, **PARTNERS[role]}
    spec = EpisodeSpec(site=site, detector=roles["detector"], estimator=roles["estimator"],
                       controller=roles["controller"], **{f"{role}_options": dict(options or {})},
                       start=StartSpec(alt_m=CHECK_ALT_M), timeout_s=CHECK_TIMEOUT_S, root_seed=seed)
    first, habits = _fly_watched(spec, role, fresh)
    if first["outcome"] == Outcome.STACK_ERROR:
        raise PluginProblem(_explain(role, target, first))
    kept = plugins.build(role, target, options, "check-plugin", role)
    second, more = _fly_watched(spec, role, kept)
    again, most = _fly_watched(spec, role, kept)
    habits |= more | most
    problem = determinism.problem(first, second, again)
    if problem:
        raise PluginProblem(f"{role} {target} {problem}{determinism.habits_sentence(habits)}")
    return role, {**first, "habits": sorted(habits)}


def _fly_watched(spec, role: str, obj) -> tuple[dict, set[str]]:
    """The row of ``spec`` flown with ``obj`` in ``role``'s place, and what its calls did (determinism.watching)."""
    from harness.episode.loop import run_episode

    with determinism.watching(obj, ROLE_METHODS[role]) as habits, plugins.given_instances({role: obj}):
        row = run_episode(spec).row
    return row, habits


def _explain(role: str, target: str, row: dict) -> str:
    reason = row["reason"]
    hint = ""
    if "AttributeError" in reason and ("never given to a plug-in" in reason or "EpisodeContext has no" in reason
                                       or "is not declared by site" in reason):
        hint = (" It reached for something a vehicle does not know: a stack gets the Frame (image, capture "
                "time, camera), detections, the navigation estimate and the site's declared priors only.")
    elif "contract error" in reason:
        hint = " It returned the wrong kind of value: see harness/plugins.py and examples/templates/."
    where = ""
    tb = (row.get("traceback") or "").strip().splitlines()
    if tb and tb[-1].strip().split(": ", 1)[-1] not in reason:
        where = f" (last line of the traceback: {tb[-1].strip()})"
    return f"{role} {target} failed in its first episode: {reason}.{hint}{where}"


@click.command("check-plugin")
@click.argument("target", metavar="MODULE:CLASS")
@click.option("--options", "options_json", default=None, metavar="JSON", help="The plug-in's options, as a JSON object.")
@click.option("--site", default="L3", show_default=True, help="Site to fly.")
@click.option("--seed", default=1, show_default=True, type=int)
def check_plugin_cmd(target, options_json, site, seed):
    """Fly plug-in MODULE:CLASS through a short episode, three times on one seed, and say what is wrong with it."""
    options = None
    if options_json:
        try:
            options = json.loads(options_json)
        except json.JSONDecodeError as e:
            raise ConfigError("check-plugin", "--options", f"not JSON: {e}") from None
        if not isinstance(options, dict):
            raise ConfigError("check-plugin", "--options", "expected a JSON object")
    role, row = check_plugin(target, options, site, seed)
    verdict = "landed on the pad" if row["success"] else f"did not succeed ({row['outcome']}: {row['verdict_reason']})"
    err = "-" if row["landing_error_m"] is None else f"{row['landing_error_m']:.3f}"
    partners = ", ".join(f"{r} {n}" for r, n in PARTNERS[role].items())
    for habit in row["habits"]:
        click.echo(f"warning: {target} {habit}; its rows matched at seed {seed}, but a seeded stack should not")
    click.echo(f"ok: {target} works as {'an' if role[0] in 'aeiou' else 'a'} {role}: {row['frames']} frames from {CHECK_ALT_M:g} m at {site} with the "
               f"built-in {partners}; it {verdict} (landing error {err} m).")
    if not row["success"]:
        click.echo("  (a working plug-in need not land in this short check; run a campaign to measure it)")
