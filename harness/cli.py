"""The ``harness`` command: a thin shell over functions the tests call directly.

Subcommands live beside the code they drive and are imported only when used,
so ``harness --help`` stays fast and a missing optional part cannot break the
others. Each entry of COMMANDS / BENCH_COMMANDS is ``("module:click_command", help)``.
Errors a user can fix (HarnessError, ConfigError) print one line and exit 2.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys

import click

from harness import __version__
from harness.errors import HarnessError

#: name -> ("module:click_command", its one-line help). The help is kept here, not read from
#: the command, so that ``harness --help`` lists every command without importing any of them
#: (torch alone takes seconds); tests/test_cli_usage.py checks each line against its command.
COMMANDS: dict[str, tuple[str, str]] = {
    'run': ('harness.episode.cli:run_cmd',
        'Fly one landing episode (SITE_OR_SPEC: a site name or an episode TOML), or replay a stored one.'),
    'campaign': ('harness.campaign.cli:campaign_cmd',
        "Run campaign SPEC (a TOML file or a campaign's name) and write its results and report."),
    'report': ('harness.report.cli:report_cmd',
        "Regenerate RUN_DIR's report (report.html, episodes.csv, summary.csv) from its stored rows."),
    'regress': ('harness.report.cli:regress_cmd',
        'Compare RUN_DIR with a baseline; exit 1 on a regression.'),
    'compare': ('harness.report.compare:compare_cmd',
        'Paired comparison of RUN_A and RUN_B (the same episodes, two stacks or versions).'),
    'search': ('harness.search.cli:search_cmd',
        "Search the space of campaign SPEC (a TOML file or a campaign's name) for the episodes closest to failing (and failing), and shrink each distinct failure toward the campaign's nominal values."),
    'dataset': ('harness.perception.cli:dataset_cmd',
        'Render the stage-1 detector dataset (COCO-style JSON, 70:20:10 split).'),
    'train': ('harness.perception.cli:train_cmd',
        "Two-stage detector training (the paper's): stage1 on the dataset, stage2 on one site."),
    'scenes': ('harness.camera.cli:scenes_cmd',
        'Landing sites: list them, render sample frames with their ground truth.'),
    'docs': ('harness.docs.cli:docs_cmd',
        "The README's figures and the model card, generated from committed measurements."),
    'check-plugin': ('harness.plugin_check:check_plugin_cmd',
        'Fly plug-in MODULE:CLASS through a short episode, three times on one seed, and say what is wrong with it.'),
    'doctor': ('harness.doctor:doctor_cmd',
        'Check that this installation can render, detect and fly; say what to install or set for each failure.'),
    'pem': ('harness.perception.pem.cli:pem_cmd',
        "Perception error models: the detector's behaviour fitted on rendered frames, flown without rendering."),
    'fuzz-stacks': ('harness.external.fuzz:fuzz_stacks_cmd',
        'Fly hostile external stacks (random traffic, timing and ends) and check that the harness holds.'),
    'fuzz-specs': ('harness.campaign.spec_fuzz:fuzz_specs_cmd',
        'Mutate the shipped campaign specs and check that each is explained or refused with one error line.'),
    'nav': ('harness.dynamics.cli:nav_cmd',
        "The vehicle's navigation: fit the fast levels (typical, poor) to EKF2."),
}

BENCH_COMMANDS: dict[str, tuple[str, str]] = {
    'dynamics': ('harness.dynamics.bench:bench_dynamics_cmd',
        'Steps per second and real-time factor of the vehicle + autopilot at 240 Hz.'),
    'render': ('harness.camera.bench:bench_render_cmd',
        'ms per 640x480 RGB frame + ground truth, one core, per backend.'),
    'detector': ('harness.perception.bench:bench_detector_cmd',
        'Median ms per 640x480 frame: CLAHE + Faster R-CNN inference, torch and onnx.'),
    'episode': ('harness.episode.bench:bench_episode_cmd',
        "Real-time factor of one full-perception (render + Faster R-CNN), one PEM and one oracle episode, one core, with the wall time per control step of each stage of the loop (render, truth, preprocess, detect, estimate, control, telemetry, physics, other) and the full loop's projected real-time factor with a 10 ms detector."),
    'campaign': ('harness.campaign.bench:bench_campaign_cmd',
        'Episodes per minute with 1 and 2 workers (process pool, oracle detector).'),
    'train': ('harness.perception.train_bench:bench_train_cmd',
        "Seconds per iteration of a stage-2 fine-tune on one core, and the recipe's projected time against the paper's 623 s."),
    'all': ('harness.bench_all:bench_all_cmd',
        'Every bench, each in a fresh process, into one JSON object with when/where it was measured.'),
}


def _available(table: dict[str, tuple[str, str]]) -> dict[str, str]:
    """Only the commands whose module exists (--help lists real work only): name -> target."""
    out = {}
    for name, (target, _) in table.items():
        mod = target.split(":")[0]
        if importlib.util.find_spec(mod) is not None:
            out[name] = target
    return out


class LazyGroup(click.Group):
    def __init__(self, *args, lazy: dict[str, tuple[str, str]] | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.lazy = lazy or {}

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(_available(self.lazy)))

    def format_commands(self, ctx, formatter):
        """The commands and their one-line help, the lazy ones from the table (nothing imported)."""
        names = self.list_commands(ctx)
        if not names:
            return
        limit = formatter.width - 6 - max(len(n) for n in names)
        rows = []
        for name in names:
            if name in self.lazy:
                rows.append((name, click.utils.make_default_short_help(self.lazy[name][1], limit)))
            elif (cmd := super().get_command(ctx, name)) is not None and not cmd.hidden:
                rows.append((name, cmd.get_short_help_str(limit)))
        with formatter.section("Commands"):
            formatter.write_dl(rows)

    def get_command(self, ctx, name):
        cmd = super().get_command(ctx, name)
        if cmd is not None:
            return cmd
        target = _available(self.lazy).get(name)
        if target is None:
            return None
        mod_name, _, attr = target.partition(":")
        return getattr(importlib.import_module(mod_name), attr)


@click.group(cls=LazyGroup, lazy=COMMANDS, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="harness")
def cli():
    """Validate vision-based autonomous landing of a quadcopter in JSBSim."""


@cli.group(cls=LazyGroup, lazy=BENCH_COMMANDS, invoke_without_command=True)
@click.option("--all", "run_all", is_flag=True, help="Run every bench: the same as `bench all`.")
@click.option("--json", "as_json", is_flag=True, help="With --all: print one JSON object.")
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="With --all: also write it to FILE.")
@click.pass_context
def bench(ctx, run_all, as_json, out):
    """Benchmarks: speed figures with ratios against a baseline in one run."""
    if ctx.invoked_subcommand is not None:
        if run_all or as_json or out:
            raise click.UsageError("--all/--json/--out go after `bench` only without a bench name")
        return
    if not run_all:
        click.echo(ctx.get_help())
        return
    ctx.invoke(bench.get_command(ctx, "all"), as_json=as_json, out=out)


def main(argv: list[str] | None = None) -> int:
    try:
        # with standalone_mode=False, click returns ctx.exit(n)'s code instead of exiting
        rv = cli.main(args=argv, prog_name="harness", standalone_mode=False)
    except HarnessError as e:
        click.echo(f"error: {e}", err=True)
        return e.exit_code
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 130
    except click.UsageError as e:
        # bad input is one line, as every other input error: the command's
        # --help says the rest
        cmd = f" {e.ctx.command_path}" if e.ctx is not None else ""
        click.echo(f"error:{cmd}: {e.format_message()}", err=True)
        return e.exit_code
    except click.ClickException as e:
        e.show()
        return e.exit_code
    except click.exceptions.Exit as e:
        return e.exit_code
    return rv if isinstance(rv, int) and not isinstance(rv, bool) else 0


if __name__ == "__main__":
    sys.exit(main())
