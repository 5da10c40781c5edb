"""A report names each column's policy and the hash of its weights, and tells the columns whose
weights are no longer the ones footfall/policies/ ships."""

import hashlib
import json

from footfall.experiments.report import markdown
from footfall.experiments.report.entries import read_runs
from footfall.experiments.report.freshness import stale_columns


def _report(root, hashes):
    """A report folder with one experiment JSON per (folder, policy) and the hash it recorded."""
    for folder, (policy, sha) in hashes.items():
        (root / folder).mkdir(parents=True)
        (root / folder / "velocity.json").write_text(json.dumps({"policy": policy, "policy_sha256": sha,
                                                                 "summary": {"mae_mps": 0.02}}))


def _ship(policies, name, weights: bytes) -> str:
    (policies / name).mkdir(parents=True, exist_ok=True)
    (policies / name / "policy.pt").write_bytes(weights)
    return hashlib.sha256(weights).hexdigest()


def test_a_report_is_fresh_until_a_policy_is_reshipped(tmp_path):
    policies, report = tmp_path / "policies", tmp_path / "report"
    ls, lipm = _ship(policies, "ls", b"ls weights"), _ship(policies, "lipm", b"lipm weights")
    _report(report, {"ls_pybullet": ("ls", ls), "ls_test_regulator_mujoco": ("ls", ls),
                     "lipm_pybullet": ("lipm", lipm)})
    assert stale_columns(report, policies) == []
    new_ls = _ship(policies, "ls", b"retrained ls weights")
    assert stale_columns(report, policies) == [f"ls (report {ls[:12]}, ships {new_ls[:12]})",
                                               f"ls + regulator (report {ls[:12]}, ships {new_ls[:12]})"]
    (policies / "lipm" / "policy.pt").unlink()
    assert stale_columns(report, policies)[0] == f"lipm (report {lipm[:12]}, ships nothing)"


def test_a_column_with_experiments_of_two_weights_is_stale(tmp_path):
    policies, report = tmp_path / "policies", tmp_path / "report"
    old, new = hashlib.sha256(b"old").hexdigest(), _ship(policies, "ls", b"new")
    _report(report, {"ls_pybullet": ("ls", new), "ls_mujoco": ("ls", old)})
    both = ", ".join(sorted((old[:12], new[:12])))
    assert stale_columns(report, policies) == [f"ls (report {both}, ships {new[:12]})"]


def test_the_legend_names_each_columns_policy_and_weights(tmp_path):
    report = tmp_path / "report"
    sha = hashlib.sha256(b"w").hexdigest()
    _report(report, {"ls_gaps_pybullet": ("ls_gaps", sha), "lipm_mujoco": ("runs/lipm/checkpoint.pt", sha)})
    legend = markdown._legend(read_runs(report))
    assert f"| ls_gaps | LS trained on gap courses (`footfall/policies/ls_gaps`) | {sha[:12]} |" in legend
    assert f"| lipm | LIPM (`runs/lipm/checkpoint.pt`) | {sha[:12]} |" in legend
    assert "| ls_rough | LS trained on rough ground (-) | - |" in legend  # not run


def test_a_stale_report_says_so_under_its_legend():
    from pathlib import Path

    report = Path(__file__).parent.parent / "report"
    runs = read_runs(report)
    stale = ["ls (report 029a0d26b705, ships 88aaf59b589e)"]
    text = markdown.render_markdown(runs, False, 60.0, report, None, stale)
    legend_at = text.index("| column | policy | weights")
    assert text.index("**Stale**: 1 columns ran weights", legend_at) < text.index("## Our numbers")
    assert "ls (report 029a0d26b705, ships 88aaf59b589e)" in text
    assert "**Stale**" not in markdown.render_markdown(runs, False, 60.0, report, None, [])


def test_the_committed_report_ran_the_weights_the_package_ships():
    """report/ is regenerated whenever a shipped policy changes: every column it has ran the weights in
    footfall/policies/ now, and every column of the report is there."""
    from pathlib import Path

    from footfall.experiments.report.entries import ENTRIES, column
    from footfall.experiments.report.freshness import recorded_weights

    report = Path(__file__).parent.parent / "report"
    assert stale_columns(report) == []
    recorded = recorded_weights(read_runs(report))
    assert [column(e.policy, e.regulator) for e in ENTRIES if column(e.policy, e.regulator) not in recorded] == []
