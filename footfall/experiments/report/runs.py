"""Running the report: every entry's experiments in both simulators into OUT, read back from
their JSON files, and OUT/README.md, OUT/rough_comparison.png and OUT/study drawn from them."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import time
from pathlib import Path

from footfall.controller.policy import load_policy
from footfall.errors import PolicyError, UsageError
from footfall.experiments import EVALUATIONS, protocol_for
from footfall.experiments.report.entries import ENTRIES, SIMS, dir_name, read_runs
from footfall.experiments.report.freshness import stale_columns
from footfall.experiments.report.markdown import render_markdown
from footfall.experiments.report.plots import plot_rough_comparison
from footfall.experiments.run import recorded_robot, run_experiment
from footfall.experiments.study.runs import write_tables
from footfall.io import write_text_atomic
from footfall.policies import resolve
from footfall.validation import check_output_dir


def committed_report(out: Path) -> bool:
    """Whether out holds a report that git tracks: its README.md is committed."""
    readme = out / "README.md"
    if not readme.is_file():
        return False
    try:
        done = subprocess.run(["git", "ls-files", "--error-unmatch", readme.name], cwd=out, capture_output=True,
                              timeout=10)
    except (OSError, subprocess.SubprocessError):  # no git: nothing is committed
        return False
    return done.returncode == 0


def writable_out(out: str | Path, force: bool) -> Path:
    out = check_output_dir(out, "--out")
    if committed_report(out) and not force:
        raise UsageError(f"--out {out}: holds a committed report (its README.md is tracked by git); --force "
                         "overwrites it, or choose another --out")
    return out


def read_study(study: str | Path, flag: str = "--study") -> dict:
    path = Path(study) / "study.json"
    if not path.is_file():
        raise UsageError(f"{flag} {study}: no study.json there; `footfall study --out {study}` writes it "
                         "once every seed is trained and evaluated")
    data = json.loads(path.read_text())
    if flag == BUDGET_FLAG and len(data.get("budgets") or ()) < 2:
        raise UsageError(f"{flag} {study}: evaluated at one budget; a study with --evaluate-at gives the claims at "
                         "several")
    return data


BUDGET_FLAG = "--budget-study"
STUDY_FOLDERS = {"--study": "study", BUDGET_FLAG: "study_long"}
"""Where in OUT each study's study.json, README.md and study.png go."""


def attach_study(study: str | Path, out: Path, folder: str = "study") -> None:
    """OUT/FOLDER: the study's study.json, with its README.md and study.png drawn from it here."""
    target = out / folder
    target.mkdir(exist_ok=True)
    if (Path(study) / "study.json").resolve() != (target / "study.json").resolve():
        shutil.copyfile(Path(study) / "study.json", target / "study.json")
    write_tables(target)


def _studies(out: Path, given: dict[str, str | Path | None], default: bool) -> dict[str, tuple[Path, dict]]:
    """flag -> (folder, study.json's content) for the studies given, or (default) those already in OUT."""
    found = {}
    for flag, folder in STUDY_FOLDERS.items():
        study = given.get(flag)
        if study is None and default and (out / folder / "study.json").is_file():
            study = out / folder
        if study is not None:
            found[flag] = (Path(study), read_study(study, flag))
    return found


def run_report(out: str | Path, quick: bool = False, workers: int | None = None, log=print,
               policies: dict[str, str] | None = None, resume: bool = False,
               study: str | Path | None = None, force: bool = False,
               budget_study: str | Path | None = None) -> Path:
    """policies maps an entry's key ('lipm', 'ls', 'ls_rough', ...) to a policy reference (default:
    the shipped ones). resume keeps the finished experiments already in out (same protocol, policy
    file and planner), so a report cut short goes on where it stopped. study: a finished `footfall
    study` directory, whose tables (estimates over seeds with intervals) and answers join the report
    in out/study; budget_study: one evaluated at several budgets (--evaluate-at), whose claims at each
    join it too (out/study_long). force: write into out even if it holds a committed report."""
    out = writable_out(out, force)
    studies = _studies(out, {"--study": study, BUDGET_FLAG: budget_study}, default=False)
    policies = {key: key for _, key, _, _, _ in ENTRIES} | (policies or {})
    robots = {}
    for key, ref in policies.items():  # every policy loads before the first experiment runs
        try:
            robots[key] = load_policy(resolve(ref)).robot
        except PolicyError as err:
            raise PolicyError(f"--{key.replace('_', '-')} {ref}: {err}") from None
    t0 = time.perf_counter()
    runs: dict[tuple[str, str, str], dict] = {}
    for label, key, regulator, experiments, _ in ENTRIES:
        for sim in SIMS:
            for name in experiments:
                cfg = protocol_for(name, robots[key], quick=quick)
                data = run_experiment(name, policies[key], sim, cfg, out / dir_name(key, regulator, sim), workers,
                                      planner_overrides={"ls": {"regulator": True}} if regulator else None,
                                      reuse=resume)
                if data["interrupted"]:
                    raise KeyboardInterrupt
                runs[(label, sim, name)] = data
    path = _write(out, runs, quick, studies)
    log(f"wrote {path} in {time.perf_counter() - t0:.0f} s")
    return path


def render_report(out: str | Path, study: str | Path | None = None, force: bool = False, log=print,
                  budget_study: str | Path | None = None) -> Path:
    """OUT/README.md and rough_comparison.png again from the experiments' JSON files in out (and the
    studies' study.json: study and budget_study, or out/study and out/study_long where it has them):
    nothing runs."""
    out = writable_out(out, force)
    studies = _studies(out, {"--study": study, BUDGET_FLAG: budget_study}, default=True)
    runs = stored_runs(out)
    path = _write(out, runs, ran_quick(runs), studies)
    log(f"wrote {path}")
    stale = stale_columns(out)
    if stale:
        log(f"stale: {len(stale)} columns ran weights that footfall/policies/ no longer ships: {'; '.join(stale)}")
    return path


def stored_runs(out: Path) -> dict[tuple[str, str, str], dict]:
    """Every entry's finished experiments as their JSON files in out hold them, keyed (label, sim, name)."""
    runs = {k: d for k, d in read_runs(out).items() if d.get("summary") is not None}
    missing = [str(out / dir_name(e.policy, e.regulator, sim) / f"{name}.json") for e in ENTRIES for sim in SIMS
               for name in e.experiments if (e.label, sim, name) not in runs]
    if missing:
        raise UsageError(f"--out {out}: {len(missing)} experiments have no finished JSON (first: {missing[0]}); "
                         "`footfall report --resume` runs them")
    return runs


def ran_quick(runs: dict) -> bool:
    """Whether the runs' protocols are the experiments' QUICK ones (where QUICK changes anything)."""
    def protocol(name, data):
        return json.loads(json.dumps(dataclasses.asdict(protocol_for(name, recorded_robot(data), quick=True))))
    return all(d["protocol"] == protocol(name, d) for (_, _, name), d in runs.items() if EVALUATIONS[name].QUICK)


def _write(out: Path, runs: dict, quick: bool, studies: dict[str, tuple[Path, dict]]) -> Path:
    plot_rough_comparison(runs, out / "rough_comparison.png")
    for flag, (path, _) in studies.items():
        attach_study(path, out, STUDY_FOLDERS[flag])
    experiment_s = sum(d.get("wall_clock_s", 0.0) for d in runs.values())  # resumed ones included
    data = {flag: d for flag, (_, d) in studies.items()}
    write_text_atomic(out / "README.md", render_markdown(runs, quick, experiment_s, out, data.get("--study"),
                                                        stale_columns(out), data.get(BUDGET_FLAG)))
    return out / "README.md"
