"""Whether a report still describes the policies the package ships: every experiment JSON records
the sha256 of the weights file it ran (`policy_sha256`, footfall.experiments.run), and a column is
stale where that is not the hash of `footfall/policies/NAME/policy.pt` as it is now."""

from __future__ import annotations

import hashlib
from pathlib import Path

import footfall.policies
from footfall.experiments.report.entries import ENTRIES, column, read_runs

SHIPPED_DIR = Path(footfall.policies.__file__).parent
"""footfall/policies/: NAME/policy.pt per shipped policy."""

SHORT_HASH = 12
"""Hex digits of a sha256 the report shows."""


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def recorded_weights(runs: dict[tuple[str, str, str], dict]) -> dict[str, dict[str, set[str]]]:
    """Per column (entries.column), the policies its experiments ran ({policy reference: the
    sha256s recorded for it}), from the runs keyed (label, sim, experiment)."""
    out: dict[str, dict[str, set[str]]] = {}
    for label, key, regulator, _, _ in ENTRIES:
        for (run_label, _, _), data in runs.items():
            if run_label == label and data.get("policy_sha256"):
                out.setdefault(column(key, regulator), {}).setdefault(data["policy"], set()).add(data["policy_sha256"])
    return out


def stale_columns(out: str | Path, policies_dir: str | Path = SHIPPED_DIR) -> list[str]:
    """The columns of the report in folder out whose experiments did not all run the weights the
    package ships now (policies_dir/NAME/policy.pt), each as "COLUMN (report HASH, ships HASH)";
    [] where the report is fresh."""
    stale = []
    recorded = recorded_weights(read_runs(Path(out)))
    for _, key, regulator, _, _ in ENTRIES:
        name = column(key, regulator)
        if name not in recorded:
            continue
        path = Path(policies_dir) / key / "policy.pt"
        now = file_sha256(path) if path.is_file() else None
        hashes = {h for by_policy in recorded[name].values() for h in by_policy}
        if hashes != {now}:
            report = ", ".join(sorted(h[:SHORT_HASH] for h in hashes))
            stale.append(f"{name} (report {report}, ships {now[:SHORT_HASH] if now else 'nothing'})")
    return stale
