"""What a measurement's metadata says in words: where, when and by which
command it was made (the ``measured`` object of harness.bench_all.
measurement_metadata). Shared by the README's generated blocks
(harness.docs) and the model card's PEM section (harness.perception.pem.report).
"""

from __future__ import annotations

from harness.errors import HarnessError


def commit_text(measured: dict) -> str:
    """``abc1234`` (``abc1234+changes`` when the tree differed from it), or 'unknown'."""
    sha = measured.get("git_commit")
    if not sha:
        return "unknown"
    return sha[:7] + ("+changes" if measured.get("git_dirty") else "")


def machine_text(measured: dict) -> str:
    """The machine a measurement was made on, as its metadata names it: the
    CPU model, its CPU count and the SIMD part of the numeric platform
    (harness.numerics: what decides a row's last bits), e.g. ``AMD EPYC, 2
    CPUs, x86_64 avx2+fma [e23db164]``; what the metadata does not record is said so."""
    simd = (measured.get("numeric_platform") or "").split(";")[0].strip()
    parts = [measured.get("cpu_model") or "CPU model not recorded"]
    if measured.get("cpus"):
        parts.append(f"{measured['cpus']} CPUs")
    parts.append(simd or "numeric platform not recorded")
    return ", ".join(parts)


def provenance_sentence(measured: dict, what: str) -> str:
    """The sentence every block opens with: when, by which command, at which version, on which machine."""
    for key in ("date", "command"):
        if not measured.get(key):
            raise HarnessError(f"{what}: its metadata has no {key!r}")
    return (f"Measured on {measured['date']} by `{measured['command']}` "
            f"(harness {measured.get('version', '?')}, commit {commit_text(measured)}; machine: {machine_text(measured)})")
