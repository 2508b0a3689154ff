"""The user's guide (docs/, mkdocs.yml) and the README: the site builds with
warnings as errors, their links resolve, and every code block is checked:
each TOML block parses and, if it is a campaign or a site, loads as one;
each `harness` command names a real command and only its real options; the
quick ones run. The blocks that fly campaigns are checked, not flown (the
suite flies the same campaigns in tests/campaign and tests/report)."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import click
import pytest

REPO = Path(__file__).resolve().parents[1]
DOCUMENTS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md")), *sorted((REPO / "docs" / "reference").glob("*.md"))]
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
#: commands of the guide run in full here, from a folder outside the checkout (the README's promise: they
#: work from any folder): quick, and writing nothing outside a temporary folder
RUN_IN_FULL = ("harness --help", "harness scenes list", "harness campaign --explain quick",
               "harness run L3 --detector oracle --seed 1")


def _blocks(lang: str) -> list[tuple[Path, str]]:
    return [(doc, m.group(2)) for doc in DOCUMENTS for m in FENCE.finditer(doc.read_text()) if m.group(1) == lang]


def _commands() -> list[tuple[Path, list[str]]]:
    """Every `harness ...` command line of the untyped fenced blocks (env
    assignments and `.venv/bin/` dropped, `&&` chains split, comments cut)."""
    out = []
    for doc, body in _blocks(""):
        if doc.name == "architecture.md":
            continue  # its fenced blocks are diagrams of the rooms, not commands
        for line in body.splitlines():
            for part in line.split("#", 1)[0].split("&&"):
                try:
                    words = shlex.split(part)
                except ValueError:
                    continue
                while words and re.match(r"^[A-Z_]+=", words[0]):
                    words.pop(0)
                if words and words[0].endswith("harness") and "/" not in words[0].replace(".venv/bin/", ""):
                    out.append((doc, words[1:]))
    return out


def test_the_guide_builds_offline_with_warnings_as_errors(tmp_path):
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
                         cwd=REPO, capture_output=True, text=True, timeout=300, env={"NO_MKDOCS_2_WARNING": "1",
                                                                                      "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stdout + res.stderr
    page = (tmp_path / "site" / "reference" / "parameters.html").read_text()
    assert "illumination" in page and "wind_speed_mps" in page
    assert (tmp_path / "site" / "measurements.html").is_file()


def test_every_page_is_in_the_nav_and_every_relative_link_resolves():
    nav = (REPO / "mkdocs.yml").read_text()
    for page in DOCUMENTS[1:]:
        assert str(page.relative_to(REPO / "docs")) in nav, f"{page} is in no nav entry of mkdocs.yml"
    for doc in DOCUMENTS:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if re.match(r"^[a-z]+:", target):
                continue
            assert (doc.parent / target).exists(), f"{doc.name}: link to {target} resolves to nothing"


def test_the_readme_is_short_and_names_the_two_set_up_commands():
    text = (REPO / "README.md").read_text()
    assert len(text.splitlines()) <= 130
    assert "make demo" in text and "make test" in text


@pytest.mark.parametrize("doc, body", _blocks("toml"), ids=lambda v: v.name if isinstance(v, Path) else "")
def test_every_toml_block_loads(doc, body, monkeypatch):
    from harness.campaign.spec import campaign_from_dict

    monkeypatch.syspath_prepend(str(REPO / "examples"))  # the tutorial's plug-ins, as PYTHONPATH=examples gives them
    data = tomllib.loads(body)
    if "campaign" in data:
        spec = campaign_from_dict(data, source=f"{doc.name} block")
        assert spec.n_episodes >= 1


def _leaf(args: list[str]) -> tuple[click.Command, list[str], str]:
    """The click command ``args`` names (through the groups) and the words left for it."""
    from harness.cli import cli

    cmd, path = cli, "harness"
    ctx = click.Context(cli, info_name="harness")
    while isinstance(cmd, click.Group) and args and not args[0].startswith("-"):
        sub = cmd.get_command(ctx, args[0])
        assert sub is not None, f"{path}: no command {args[0]!r}"
        cmd, path, args = sub, f"{path} {args[0]}", args[1:]
        ctx = click.Context(cmd, info_name=args[0] if args else path)
    return cmd, args, path


def test_every_harness_command_in_the_docs_names_real_commands_and_options():
    commands = _commands()
    assert len(commands) > 40  # every page's commands, not a handful
    for doc, args in commands:
        cmd, rest, path = _leaf(list(args))
        known = {o for p in cmd.params for o in (*getattr(p, "opts", ()), *getattr(p, "secondary_opts", ()))}
        known |= {"--help"}
        for word in rest:
            if word.startswith("--"):
                opt = word.split("=", 1)[0]
                assert opt in known, f"{doc.name}: `{path}` has no option {opt} ({' '.join(args)})"


def test_every_campaign_a_docs_command_flies_loads(tmp_path, monkeypatch):
    """The short variant of each block that flies a campaign or a search: its
    spec is found (by name or path, from the checkout) and loads, as
    ``--explain`` would, with every stack built and every checkpoint found."""
    from harness import paths
    from harness.campaign.spec import load_campaign

    monkeypatch.syspath_prepend(str(REPO / "examples"))
    monkeypatch.chdir(REPO)
    (tmp_path / "mine.toml").write_text(dict((d.name, b) for d, b in _blocks("toml"))["your-stack.md"])
    loaded = set()
    for _, args in _commands():
        if args and args[0] in ("campaign", "search"):
            target = next((a for a in args[1:] if not a.startswith("-")), None)
            if target is None or target in loaded:
                continue
            spec = tmp_path / "mine.toml" if target == "mine.toml" else paths.campaign_file(target)
            assert load_campaign(spec).n_episodes >= 1, target
            loaded.add(target)
    assert {"quick", "scenes/campaigns/generalisation.toml", "mine.toml"} <= loaded


@pytest.mark.parametrize("line", RUN_IN_FULL)
def test_the_quick_commands_of_the_guide_run(line, tmp_path):
    assert any(" ".join(["harness", *a]).startswith(line) for _, a in _commands()), f"{line!r} is in no code block"
    res = subprocess.run([sys.executable, "-m", "harness.cli", *shlex.split(line)[1:]], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300, env={"PATH": "/usr/bin:/bin", "PYOPENGL_PLATFORM": "osmesa",
                                                      "HOME": str(tmp_path)})
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip()
