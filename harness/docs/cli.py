"""``harness docs``: check, write and record the generated blocks of the README
and of the user's guide, and fly a recording again.

The subcommands::

    harness docs check              exit 1 naming each block that differs from its measurement
    harness docs write              regenerate the blocks and models/MODEL_CARD.md in place
    harness docs record NAME RUN    record a finished campaign run as block NAME's measurement
    harness docs verify NAME        fly a sample of recorded campaign NAME again

and ``harness docs`` alone prints the README's blocks as the measurements give
them now. The flags of the version before the subcommands (``--check``,
``--write``, ``--record-paper RUN_DIR``, ..., ``--verify NAME``) still work,
hidden from ``--help``, for one version: each prints one deprecation line to
stderr and then does what its subcommand does, with the same exit status.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import click
from click.core import ParameterSource

from harness.docs.engine import readme_blocks, readme_text, render_blocks, stale_documents, write_documents
from harness.docs.recording import RECORDERS
from harness.docs.sources import Sources
from harness.docs.verify import recorded_folders, verify_path

#: The old flags (parameter name -> flag) and the subcommand each became, for the deprecation line.
OLD_FLAGS = {
    "check": ("--check", "check"),
    "write": ("--write", "write"),
    "record_run": ("--record-paper", "record paper RUN_DIR"),
    "record_gen": ("--record-generalisation", "record generalisation RUN_DIR"),
    "record_mov": ("--record-moving", "record moving RUN_DIR"),
    "record_ext": ("--record-external", "record external RUN_DIR"),
    "record_obs": ("--record-obstacles", "record obstacles RUN_DIR"),
    "verify_name": ("--verify", "verify NAME"),
}
#: Which recording each old --record-* flag is.
OLD_RECORD = {"record_run": "paper", "record_gen": "generalisation", "record_mov": "moving", "record_ext": "external",
              "record_obs": "obstacles"}
_RUN_DIR = click.Path(file_okay=False, exists=True)


def _source_options(f):
    """--readme, --baselines, --models and --guide: where the documents and their measurements are."""
    for option in reversed((
        click.option("--readme", type=click.Path(dir_okay=False), default=str(Sources.readme), show_default=True,
                     help="the README, whose generated blocks are kept"),
        click.option("--baselines", type=click.Path(file_okay=False), default=str(Sources.baselines),
                     show_default=True, help="the committed measurements (BASELINES)"),
        click.option("--models", type=click.Path(file_okay=False), default=str(Sources.models), show_default=True,
                     help="the shipped models: the detectors' evaluations, the PEM checks, MODEL_CARD.md"),
        click.option("--guide", type=click.Path(file_okay=False), default=str(Sources.guide), show_default=True,
                     help="the user's guide (MkDocs pages), whose generated blocks are kept too"),
    )):
        f = option(f)
    return f


def _verify_options(hidden: bool = False):
    """The options of a verification: --sample, --other-numerics, --workers, --save (hidden: the old
    ``--verify NAME``'s, on the group)."""
    options = (
        click.option("--sample", type=click.IntRange(1), default=10, show_default=True, hidden=hidden,
                     help="How many recorded episodes to fly (drawn from the root seed's 'verify' stream)."),
        click.option("--other-numerics", is_flag=True, hidden=hidden,
                     help="Fly them under other machine code on this CPU (harness/numerics.py), the "
                          "stand-in for a second CPU."),
        click.option("--workers", type=click.IntRange(1), default=None, hidden=hidden, help="Worker processes."),
        click.option("--save", is_flag=True, hidden=hidden,
                     help="Keep the result under BASELINES/verify/ (the verify block)."),
    )

    def apply(f):
        for option in reversed(options):
            f = option(f)
        return f

    return apply


def _old_flags(f):
    """The flags before the subcommands, hidden, kept for one version (docs_cmd prints the deprecation line)."""
    options = [click.option("--check", is_flag=True, hidden=True), click.option("--write", is_flag=True, hidden=True)]
    options += [click.option(OLD_FLAGS[param][0], param, type=_RUN_DIR, default=None, hidden=True)
                for param in OLD_RECORD]
    options += [click.option("--command", "run_command", default=None, hidden=True),
                click.option("--verify", "verify_name", default=None, hidden=True)]
    for option in reversed(options):
        f = option(f)
    return f


def _sources(ctx: click.Context, where: dict) -> Sources:
    """The group's Sources, with those of --readme/--baselines/--models/--guide given after the subcommand."""
    base = ctx.find_object(Sources) or Sources()
    given = {k: Path(v) for k, v in where.items() if ctx.get_parameter_source(k) is not ParameterSource.DEFAULT}
    return dataclasses.replace(base, **given)


# -- what each subcommand does (the old flags do the same) --------------------------------------------------------


def _check(ctx: click.Context, sources: Sources) -> None:
    stale = stale_documents(sources)
    if stale:
        for s in stale:
            click.echo(f"differs from its measurement: {s} (run `harness docs write`)", err=True)
        ctx.exit(1)
    click.echo("docs agree with their measurements")


def _write(sources: Sources) -> None:
    changed = write_documents(sources)
    click.echo("regenerated: " + (", ".join(changed) if changed else "nothing (all up to date)"))


def _record(sources: Sources, name: str, run_dir: Path, command: str | None) -> None:
    click.echo(f"wrote {RECORDERS[name].record(Path(run_dir), sources, command)}")


def _verify(ctx: click.Context, sources: Sources, name: str, sample: int, other_numerics: bool, workers, save: bool,
            command: str) -> None:
    """Fly ``sample`` episodes of recorded campaign ``name`` again; exit 1 where rows differ on the recording's
    own numeric platform. ``command`` is what the saved result says was run."""
    from harness.bench_all import measurement_metadata
    from harness.campaign.executors import default_workers
    from harness.report.verify import format_verify, load_recorded, verify

    rec = load_recorded(name, sources.baselines, recorded_folders())  # an unknown name stops here
    result = verify(rec, sample, workers or default_workers(), other_numerics)
    click.echo(format_verify(result))
    if save:
        result["measured"] = measurement_metadata(command)
        out = verify_path(sources.baselines, name, other_numerics)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result, indent=1) + "\n")
        click.echo(f"wrote {out}")
    if result["same_platform"] and result["identical"] < result["sample"]:  # a failed check, as regress's
        click.echo(f"error: {result['sample'] - result['identical']} of {result['sample']} rows differ on the "
                   "recording's own numeric platform, where they replay bit for bit", err=True)
        ctx.exit(1)


def _verify_command(prefix: str, name: str, sample: int, other_numerics: bool) -> str:
    return f"{prefix} {name} --sample {sample}" + (" --other-numerics" if other_numerics else "")


# -- the command ----------------------------------------------------------------------------------------------


@click.group("docs", invoke_without_command=True)
@_old_flags
@_verify_options(hidden=True)
@_source_options
@click.pass_context
def docs_cmd(ctx, readme, baselines, models, guide, sample, other_numerics, workers, save, run_command, **old):
    """The README's figures and the model card, generated from committed measurements.

    Alone, `harness docs` prints the README's blocks as the measurements give them now.
    """
    ctx.obj = Sources(Path(readme), Path(baselines), Path(models), Path(guide))
    given = [param for param in OLD_FLAGS if old[param]]
    if ctx.invoked_subcommand is not None:
        if given:
            raise click.UsageError(f"{OLD_FLAGS[given[0]][0]} goes without a subcommand (it is the old form of "
                                   f"`harness docs {OLD_FLAGS[given[0]][1]}`)")
        return
    if len(given) > 1:
        raise click.UsageError("give one of --check, --write, --record-paper, --record-generalisation, "
                               "--record-moving, --record-external, --record-obstacles, --verify")
    if not given:
        for name, body in render_blocks(ctx.obj, readme_blocks(readme_text(ctx.obj))).items():
            click.echo(f"<!-- generated: {name} -->\n{body}<!-- /generated -->")
        return
    flag, new = OLD_FLAGS[given[0]]
    click.echo(f"note: `harness docs {flag}` is deprecated; use `harness docs {new}`", err=True)
    if given[0] == "check":
        _check(ctx, ctx.obj)
    elif given[0] == "write":
        _write(ctx.obj)
    elif given[0] == "verify_name":
        name = old["verify_name"]
        _verify(ctx, ctx.obj, name, sample, other_numerics, workers, save,
                _verify_command("harness docs --verify", name, sample, other_numerics))
    else:
        _record(ctx.obj, OLD_RECORD[given[0]], old[given[0]], run_command)


@docs_cmd.command("check")
@_source_options
@click.pass_context
def check_cmd(ctx, **where):
    """Exit 1 naming each generated block that differs from its measurement."""
    _check(ctx, _sources(ctx, where))


@docs_cmd.command("write")
@_source_options
@click.pass_context
def write_cmd(ctx, **where):
    """Regenerate the README's and the guide's blocks and models/MODEL_CARD.md in place."""
    _write(_sources(ctx, where))


@docs_cmd.command("record", help="Record finished campaign run RUN_DIR as the measurement of NAME's blocks ("
                  + ", ".join(RECORDERS) + ") under BASELINES.\n\n\b\n"
                  + "\n".join(f"{n}: {r.help}" for n, r in RECORDERS.items()))
@click.argument("name", type=click.Choice(list(RECORDERS)))
@click.argument("run_dir", type=_RUN_DIR)
@click.option("--command", "run_command", default=None,
              help="The command that made the run [default: harness campaign SPEC].")
@_source_options
@click.pass_context
def record_cmd(ctx, name, run_dir, run_command, **where):
    _record(_sources(ctx, where), name, Path(run_dir), run_command)


@docs_cmd.command("verify", help="Fly a sample of recorded campaign NAME (ci, generalisation, ...) again and report "
                  "how many rows match exactly, how many outcomes flip, and the sample's success against the "
                  "recording's.")
@click.argument("name")
@_verify_options()
@_source_options
@click.pass_context
def verify_cmd(ctx, name, sample, other_numerics, workers, save, **where):
    _verify(ctx, _sources(ctx, where), name, sample, other_numerics, workers, save,
            _verify_command("harness docs verify", name, sample, other_numerics))
