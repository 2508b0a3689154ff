"""``harness fuzz-specs``: mutated campaign specs through ``harness campaign SPEC --explain``.

Bad input must get one ``error:`` line and exit 2 before anything runs; a
spec that is still valid after its mutation is explained (exit 0). Anything
else (a traceback, another exit status, an error of more than one line) is a
failure of the harness's validation.

The specs are the shipped campaigns (scenes/campaigns/*.toml), each mutated
one to three times, seeded, at the text level so that both malformed TOML
and well-formed TOML with wrong values come out: a line deleted or doubled,
a value replaced by one of ``VALUES`` (wrong types, out of range, NaN,
infinite, empty, unknown names), an unknown key inserted, the file cut
short, or a byte that is not UTF-8.
"""

from __future__ import annotations

import contextlib
import io
import random
from pathlib import Path

import click

#: What a value is replaced by (chosen here: one of each kind the validation must refuse or take)
VALUES = ('-1', '0', '1e309', '-1e309', 'nan', 'inf', '"x"', '""', '[]', '{}', 'true', '"L9"', '["L3", 3]',
          '{uniform = [5, 1]}', '{choice = []}', '{normal = [0]}', '{grid = "a"}', '12345678901234567890',
          '"../../etc/passwd"', '[[1]]', '{process = []}', '3.5')


def _mutate_once(lines: list[str], rng: random.Random) -> list[str] | bytes:
    op = rng.randrange(6)
    i = rng.randrange(len(lines))
    if op == 0:
        return lines[:i] + lines[i + 1:]
    if op == 1:
        return lines[:i + 1] + [lines[i]] + lines[i + 1:]
    if op == 2:
        values = [k for k, ln in enumerate(lines) if "=" in ln and not ln.lstrip().startswith("#")]
        if values:
            k = rng.choice(values)
            key = lines[k].split("=", 1)[0]
            return lines[:k] + [f"{key}= {rng.choice(VALUES)}"] + lines[k + 1:]
        return lines
    if op == 3:
        return lines[:i + 1] + [f"not_a_key_{rng.randrange(100)} = {rng.choice(VALUES)}"] + lines[i + 1:]
    text = "\n".join(lines).encode()
    cut = rng.randrange(len(text) + 1)
    if op == 4:
        return text[:cut]
    return text[:cut] + bytes([rng.choice((0xff, 0xc3, 0x00, 0x80))]) + text[cut:]


def mutate(text: str, rng: random.Random) -> bytes:
    """One to three mutations of a spec's text (see the module)."""
    lines: list[str] | bytes = text.splitlines()
    for _ in range(rng.randint(1, 3)):
        if isinstance(lines, bytes) or not lines:
            break
        lines = _mutate_once(lines, rng)
    return lines if isinstance(lines, bytes) else ("\n".join(lines) + "\n").encode()


def explain(path: Path) -> tuple[int, str]:
    """``harness campaign PATH --explain`` in this process: (exit status, what it wrote to stderr)."""
    from harness.cli import main

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            rc = main(["campaign", str(path), "--explain"])
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 1
        except Exception as e:  # a traceback: what the fuzzer is for
            return -1, f"{type(e).__name__}: {e}"
    return int(rc or 0), err.getvalue()


def fuzz_specs(n: int, seed: int, folder: Path) -> dict:
    """``n`` mutated specs written into ``folder`` and explained; the counts and the failures (their files
    kept, the rest removed)."""
    from harness.paths import campaign_file, campaign_names

    sources = [campaign_file(name) for name in campaign_names()]
    rng = random.Random(seed)
    folder.mkdir(parents=True, exist_ok=True)
    counts, failures = {"explained": 0, "refused": 0}, []
    for k in range(n):
        src = rng.choice(sources)
        path = folder / f"{k:05d}-{src.name}"
        path.write_bytes(mutate(src.read_text(), rng))
        rc, err = explain(path)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        if rc == 0:
            counts["explained"] += 1
        elif rc == 2 and len(lines) == 1 and lines[0].startswith("error: "):
            counts["refused"] += 1
        else:
            failures.append({"spec": str(path), "from": src.name, "exit": rc, "stderr": err[-2000:]})
            continue
        path.unlink()
    return {"specs": n, **counts, "failures": failures}


@click.command("fuzz-specs")
@click.option("--specs", type=click.IntRange(min=1), default=200, show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--out", type=click.Path(file_okay=False), required=True,
              help="where the failing specs are kept (the others are removed)")
def fuzz_specs_cmd(specs, seed, out):
    """Mutate the shipped campaign specs and check that each is explained or refused with one error line."""
    f = fuzz_specs(specs, seed, Path(out))
    click.echo(f"{f['specs']} mutated specs at seed {seed}: {f['explained']} explained (exit 0), {f['refused']} "
               f"refused with one error: line (exit 2), {len(f['failures'])} failures")
    for bad in f["failures"][:10]:
        click.echo(f"  {bad['spec']} (from {bad['from']}): exit {bad['exit']}: {bad['stderr'].strip()[:300]}")
    if f["failures"]:
        raise SystemExit(1)
