"""The report's README: the paper's claims first (from a study, where one is given), the columns
with their policies and weights, the study's answers, our numbers beside the paper's, one section
per experiment with a table per simulator and the figures with their captions, then the experiments
beyond the paper and another robot's."""

from __future__ import annotations

from pathlib import Path

from footfall.experiments import BEYOND_PAPER, EVALUATIONS, EXPERIMENTS, gaps, protocol_for, push, rough
from footfall.experiments.claims.markdown import claims_by_budget, claims_table, provenance
from footfall.experiments.report.entries import (ENTRIES, PAPER_ENTRIES, ROBOT_EXPERIMENTS, SIM_NAMES, SIMS, column,
                                                 figure, of_robot, robots_of)
from footfall.errors import UsageError
from footfall.robot.scaling import REFERENCE_ROBOT
from footfall.experiments.report.freshness import SHORT_HASH, recorded_weights
from footfall.experiments.run import recorded_robot
from footfall.experiments.section import Row, Section, fmt, lookup, protocol_line
from footfall.experiments.study.markdown import answers


def _cols(runs, name: str, sim: str, entries=PAPER_ENTRIES) -> list[tuple[str, str]]:
    """(label, column) of every entry that ran the experiment in that simulator."""
    return [(e.label, column(e.policy, e.regulator)) for e in entries if (e.label, sim, name) in runs]


def _table(runs, name: str, rows: list[Row], sim: str, entries=PAPER_ENTRIES) -> str:
    """One simulator's table: a column per policy, and the paper's figures where it gives any."""
    cols = _cols(runs, name, sim, entries)
    paper = EVALUATIONS[name].PAPER
    with_paper = entries[0].robot == REFERENCE_ROBOT and any(row.paper_pair(paper) for row in rows)
    head = ["metric", *(c for _, c in cols)] + (["paper LS / LIPM"] if with_paper else [])
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for row in rows:
        cells = [row.metric]
        for label, _ in cols:
            summary = runs[(label, sim, name)]["summary"]
            cells.append(row.cell([summary]) if summary else "-")
        lines.append("| " + " | ".join(cells + ([row.paper_pair(paper) or "-"] if with_paper else [])) + " |")
    return "\n".join(lines)


def _get(runs, label, sim, name, *path):
    data = runs.get((label, sim, name))
    value = data["summary"] if data else None
    for p in path:
        value = None if value is None else value.get(p)
    return value


def _reading(runs, robot) -> list[str]:
    """Our numbers beside the paper's, per experiment (PyBullet), without ranking: one seed per policy."""
    sim, out = "pybullet", []
    checks = [
        ("velocity tracking (MAE at 0.5 m/s) [m/s]", "velocity", ("mae_mps",), ".4f", ".4f",
         lambda planner: EXPERIMENTS["velocity"].PAPER[planner]["mae_mps"]),
        ("footstep tracking (MAE at 0.6 m/s) [m]", "steps", ("mae_m",), ".4f", ".3f",
         lambda planner: EXPERIMENTS["steps"].PAPER[planner]["mae_m"]),
        ("electrical cost of transport E / (m g d)", "cot", ("electrical_dimensionless",), ".3f", ".2f",
         lambda planner: EXPERIMENTS["cot"].PAPER[planner]["electrical_dimensionless"]),
    ]
    for impulse in protocol_for("push", robot).max_impulses_ns:
        k = f"{impulse:g}"
        checks.append((f"push recovery at {k} N s", "push", ("per_impulse", k, "success_rate"), ".2f", ".2f",
                       lambda planner, k=k: push.PAPER[planner].get(k)))
    for what, name, path, spec, paper_spec, paper in checks:
        lipm, ls = (_get(runs, label, sim, name, *path) for label in ("LIPM", "LS"))
        if lipm is None or ls is None:
            continue
        out.append(f"- **{what}**: LIPM {fmt(lipm, spec)}, LS {fmt(ls, spec)} in PyBullet; the paper: LIPM "
                   f"{fmt(paper('lipm'), paper_spec)}, LS {fmt(paper('ls'), paper_spec)}.")
    lipm, ls = (_get(runs, label, sim, "rough", "mean_success_rate") for label in ("LIPM", "LS"))
    if lipm is not None and ls is not None:
        ratio = f"{ls / lipm:.2f}x" if lipm > 0 else "infinitely many times"
        out.append(f"- **rough terrain, blind**: mean success LIPM {lipm:.2f}, LS {ls:.2f} in PyBullet, LS {ratio} "
                   f"LIPM's (the paper: about {rough.PAPER['ls']['mean_success_ratio_to_lipm']:g}x).")
    rough_ls = _get(runs, "LS trained on rough ground", sim, "rough", "mean_success_rate")
    if rough_ls is not None and ls is not None:
        out.append(f"- **training on rough ground** (beyond the paper): LS's mean success {ls:.2f} before, "
                   f"{rough_ls:.2f} after (PyBullet).")
    out += _robust_reading(runs, sim, robot)
    for label in ("LIPM", "LS", "LS trained on gap courses"):
        rows = _get(runs, label, sim, "gaps", "per_width")
        if rows:
            out.append(f"- **gaps, {label}**: with the height map it crosses {_widest(rows, 0.5)} at least half "
                       f"the time and {_widest(rows, 0.8)} at least 8 times in 10; 30 cm "
                       f"{fmt(rows[-1].get('success_map'), '.1f')} (PyBullet; the paper: LS up to 30 cm).")
    for label in ("LIPM", "LS"):
        falls = [_get(runs, label, s, "duration", "falls") for s in SIMS]
        if None not in falls:
            out.append(f"- **step duration, {label}**: {falls[0]} falls in PyBullet and {falls[1]} in MuJoCo over "
                       f"T_d = 0.20-0.40 s (the paper: none).")
    plain = _get(runs, "LS", sim, "velocity", "mae_mps")
    for label, how in (("LS + regulator", "switched on at test time"),
                       ("LS trained with regulator", "on in fine-tuning")):
        reg = _get(runs, label, sim, "velocity", "mae_mps")
        if reg is not None and plain is not None:
            out.append(f"- **the Raibert-type regulator**, {how}: LS's velocity MAE {fmt(plain)} without, "
                       f"{fmt(reg)} with (PyBullet). The paper credits LS's tracking to it.")
    return out


def _widest(per_width: list[dict], rate: float) -> str:
    """The widest gap crossed with the height map at least `rate` of the time, and every narrower one too."""
    widest = gaps.widest_crossed(per_width, rate)
    return "no width" if widest is None else f"up to {100 * widest:g} cm"


def _robust_reading(runs, sim: str, robot) -> list[str]:
    """The policy trained with pushes on rough ground against the paper's LS figures, beside flat-ground LS."""
    robust = "LS trained with pushes on rough ground"
    parts = []
    for k in (f"{i:g}" for i in protocol_for("push", robot).max_impulses_ns):
        a, b = (_get(runs, label, sim, "push", "per_impulse", k, "success_rate") for label in ("LS", robust))
        if b is not None:
            parts.append(f"push recovery at {k} N s {fmt(a, '.2f')} -> {fmt(b, '.2f')} (the paper's LS "
                         f"{fmt(push.PAPER['ls'].get(k), '.2f')})")
    level = 0.02
    a, b = (lookup(_get(runs, label, sim, "rough", "per_level") or [], "amplitude_m", level, "success_rate")
            for label in ("LS", robust))
    if b is not None:
        parts.append(f"blind +-{100 * level:g} cm success {fmt(a, '.2f')} -> {fmt(b, '.2f')}")
    for what, name, key, spec in (("velocity MAE", "velocity", "mae_mps", ".4f"), ("footstep MAE", "steps", "mae_m", ".4f")):
        a, b = (_get(runs, label, sim, name, key) for label in ("LS", robust))
        if b is not None:
            parts.append(f"{what} {fmt(a, spec)} -> {fmt(b, spec)}")
    if not parts:
        return []
    return ["- **training with pushes on rough ground** (beyond the paper), LS -> that policy: " + "; ".join(parts)
            + " (PyBullet)."]


def _training_notes(runs) -> list[str]:
    """How the two policies of the paper were trained, from their metadata."""
    lines = ["- the LS policy is trained with its Raibert-type regulator off (the study compares LS trained",
             "  with and without it); `ls + regulator` is that policy with the regulator switched on at test time;"]
    meta = {label: next((d["policy_meta"] for (lab, _, _), d in runs.items() if lab == label), None)
            for label in ("LIPM", "LS")}
    if all(m and "from_scratch" in m for m in meta.values()):
        how = "; ".join(f"{label} {'from scratch' if m['from_scratch'] else 'fine-tuned'}, "
                        f"{m['lineage_samples'] / 1e6:.1f} M samples" for label, m in meta.items())
        lines.append(f"- training: {how}; one seed each, so a difference smaller than seed-to-seed spread is "
                     "no direction;")
        m = meta["LS"]
        if m.get("push_velocity_mps") is not None:
            lines.append(f"- pushes: BRUCE weighs 4.6 kg, so 7 N s is a 1.5 m/s change of the whole robot's velocity; "
                         f"training adds U[-{m['push_velocity_mps']:g}, {m['push_velocity_mps']:g}] m/s to the base "
                         f"every {m['push_interval_s']:g} s;")
    return lines


def _study_section(study: dict | None) -> list[str]:
    single_seed = ("The rest of this report is one seed per policy (the shipped ones) and ranks nothing on its own: "
                   "it puts numbers beside each other and beside the paper's.")
    if study is None:
        return [single_seed + " `footfall study` trains each configuration with several seeds and `footfall report "
                "--study DIR` puts its intervals here.", ""]
    configs = study["configurations"]
    seeds = len(next(iter(configs.values()))["seeds"])
    return ["## Seeds and intervals (`footfall study`)", "",
            f"{', '.join(configs)}: {seeds} seeds each, {study['iterations']} iterations from scratch, "
            f"evaluated in {study['sim']}, {provenance(study)}. "
            "Every metric with its 95 % interval over the seeds (Wilson for proportions, Student's t on the log "
            "for positive quantities), the answers to the paper's questions and every other pair: "
            "[study/README.md](study/README.md); every seed's numbers: [study/study.json](study/study.json). A "
            "direction is stated only where Welch's t on the seeds finds one (95 %, unadjusted):", "",
            *answers(study), "",
            single_seed, ""]


def _legend(runs) -> list[str]:
    """What each column of the tables is: its policy and the sha256 of the weights its experiments
    ran (freshness.stale_columns tells a column whose weights footfall/policies/ no longer ships)."""
    recorded = recorded_weights(runs)
    lines = ["| column | policy | weights (sha256, first 12 hex) |", "|---|---|---|"]
    for label, key, reg, _, _ in ENTRIES:
        name = column(key, reg)
        what = f"{label}: the ls policy, its regulator switched on at test time" if reg else label
        refs = recorded.get(name, {})
        policy = ", ".join(f"`footfall/policies/{ref}`" if ref == key else f"`{ref}`" for ref in refs) or "-"
        hashes = ", ".join(sorted(h[:SHORT_HASH] for by_ref in refs.values() for h in by_ref)) or "-"
        lines.append(f"| {name} | {what} ({policy}) | {hashes} |")
    return lines + [""]


def render_markdown(runs: dict, quick: bool, seconds: float, out_dir: str | Path = ".",
                    study: dict | None = None, stale: list[str] = (), budget_study: dict | None = None) -> str:
    """The report's README; stale: the columns whose weights footfall/policies/ no longer ships
    (freshness.stale_columns), named under the legend so that the page says it is out of date;
    budget_study: a study evaluated at several budgets, its claims at each after the claims table."""
    robot = _robot(runs, REFERENCE_ROBOT)
    parts = [
        "# footfall evaluation report" + (" (quick)" if quick else ""),
        "",
        *(claims_table(study, out_dir) if study is not None else
          ["## The paper's claims", "", "Rendered without a study: `footfall report --study DIR`, with a finished "
           "`footfall study`, puts the table of the paper's claims, with each pair's seeds and intervals, here.", ""]),
        *(claims_by_budget(budget_study, "[study_long/README.md](study_long/README.md)")
          if budget_study is not None else []),
        "## This report", "",
        f"Generated by `footfall report{' --quick' if quick else ''}` at {_commits(runs)} "
        f"in {seconds / 60:.1f} min of experiments. Each experiment has two tables: our policies in PyBullet "
        "(sim-to-sim, as the paper), then in MuJoCo (the training simulator), beside the paper's figures. Raw "
        "data, protocols and seeds: the JSON files next to each figure; rerunning the command with as many "
        "worker processes gives the same numbers. The columns:",
        "",
        *_legend(runs),
        *([f"**Stale**: {len(stale)} columns ran weights that `footfall/policies/` no longer ships: "
           + "; ".join(stale) + ". `footfall report --force` runs them again.", ""] if stale else []),
        *_study_section(study),
        "## Our numbers beside the paper's (shipped policies)",
        "",
        *_reading(runs, robot),
        "",
        "Read these with what differs from the paper's setup:",
        "",
        *_training_notes(runs),
        "- cost of transport: `J/(kg m)` is energy / (mass x distance); the paper's 0.2-0.4, from",
        "  Torricelli et al., are on the scale of our dimensionless energy / (m g d), not of J/(kg m), and",
        "  the electrical figure rests on an assumed winding resistance;",
        "- gaps: a foot is 8.5 cm long (the toe 5 cm ahead of the ankle, the heel 3.5 cm behind), so a",
        "  step of l ankle to ankle clears l - 0.085 m; the gap-aware footsteps place the toe at the edge",
        "  and cross with up to 0.385 m, BRUCE's straight-leg stride, which clears 0.30 m;",
        "",
    ]
    for name, module in EXPERIMENTS.items():
        cfg = protocol_for(name, robot, quick=quick)
        parts += _section(runs, name, module.report_section(cfg), cfg)
    parts += _beyond_paper(runs, robot, quick)
    for other in robots_of()[1:]:
        parts += _robot_section(runs, other, quick)
    return "\n".join(parts) + "\n"


def _commits(runs) -> str:
    """The commits the columns ran at: more than one where `--resume` added columns later."""
    commits = list(dict.fromkeys(data["git_commit"] for data in runs.values()))
    return (f"commit {commits[0]}" if len(commits) == 1 else
            f"commits {', '.join(commits)} (each column's JSON names its own)")


def _robot(runs, name: str):
    """The robot `name` as its entries' runs recorded it (None where none ran): a column holds
    its own robot's policy, so a run of another robot is refused."""
    labels = {e.label for e in of_robot(name)}
    mine = [data for (label, _, _), data in runs.items() if label in labels]
    ran = {data.get("robot", {}).get("name", REFERENCE_ROBOT) for data in mine} - {name}
    if ran:
        raise UsageError(f"the report's columns of {name} ran {', '.join(sorted(ran))}: each robot's columns hold "
                         f"that robot's policies")
    return recorded_robot(mine[0]) if mine else None


PLANS = "LS trained on footstep plans"
"""The column fine-tuned for what plans ask, beside LS in the experiments beyond the paper."""


def _beyond_paper(runs, robot, quick: bool) -> list[str]:
    """The experiments of BEYOND_PAPER, each for BRUCE's columns that run it, in both simulators;
    nothing where none ran (a report from before them)."""
    if not any(name in BEYOND_PAPER for _, _, name in runs):
        return []
    turn = next((d for (label, _, name), d in runs.items() if (label, name) == (PLANS, "turn")), {})
    yaw = (turn.get("trained_ranges") or {}).get("yaw_rate_radps")
    lines = ["## Beyond the paper: footsteps as the command", "",
             "The paper commands a velocity; a footstep plan (docs/plans.md) commands each footstep, "
             "the policy's commands drawn anew at every touchdown. These experiments ask what walking on "
             "plans takes: stepping stones, a footstep on each stone and no height map; turning at a commanded yaw "
             "rate, as a plan's turns ask; and walking to a spot and stopping there. `ls` never trained on turns or "
             "plans (its yaw rate held at 0, its commands for seconds at a time): it walks them as far as they look "
             "like its training, and `turn` runs it beyond its trained range on purpose. `ls_plans` is LS trained "
             "with turning" + (f" (yaw rates {yaw[0]:g} to {yaw[1]:g} rad/s)" if yaw else "")
             + " and on commands drawn anew at touchdowns (docs/plans.md). One seed each, as the rest of this "
             "report.", ""]
    for name in BEYOND_PAPER:
        cfg = protocol_for(name, robot, quick=quick)
        lines += _section(runs, name, EVALUATIONS[name].report_section(cfg), cfg,
                          tuple(e for e in PAPER_ENTRIES if name in e.experiments), "###")
    return lines


def _robot_section(runs, name: str, quick: bool) -> list[str]:
    """Another robot's pair on the paper's flat-ground experiments, in both simulators."""
    robot, entries = _robot(runs, name), of_robot(name)
    if robot is None:
        return []
    r = robot.scale.length_ratio
    lines = [f"## Another robot: {name}", "",
             f"{' and '.join(f'`{e.policy}`' for e in entries)}, trained from scratch with `footfall train --robot "
             f"{name}`. Every protocol is BRUCE's Froude-scaled to this robot (legs {r:.3f} times BRUCE's: speeds "
             "and step durations by their square root, impulses by the mass ratio times it; docs/robots.md), so "
             "the paper's BRUCE figures are not beside them.", ""]
    for exp in ROBOT_EXPERIMENTS:
        cfg = protocol_for(exp, robot, quick=quick)
        lines += _section(runs, exp, EXPERIMENTS[exp].report_section(cfg), cfg, entries, "###")
    return lines


def _section(runs, name: str, section: Section, cfg, entries=PAPER_ENTRIES, heading: str = "##") -> list[str]:
    note = f" {section.note}" if section.note else ""
    lines = [f"{heading} {section.title}", "", f"Protocol: {protocol_line(cfg)}.{note}", ""]
    if section.rows:
        for sim in SIMS:
            if _cols(runs, name, sim, entries):
                lines += [f"{SIM_NAMES[sim]}:", "", _table(runs, name, section.rows, sim, entries), ""]
    if section.figures == "pair":
        lines += _pair(runs, name, section.caption, entries)
    elif section.figures == "every":
        for label, key, reg, _, _ in entries:
            for sim in SIMS:
                if (label, sim, name) in runs:
                    lines += [f"![{name}, {label}, {SIM_NAMES[sim]}]({figure(key, reg, sim, name)})", "",
                              f"*{label} in {SIM_NAMES[sim]}: {section.caption}*", ""]
    if section.figures != "every":
        lines += [_everyfigure(runs, name, section.caption if section.figures != "pair" else "", entries), ""]
    if section.extra:
        lines += [section.extra, ""]
    return lines


def _pair(runs, name: str, caption: str, entries=PAPER_ENTRIES) -> list[str]:
    """The first two entries in PyBullet, side by side, with the caption: a robot's pair (LIPM and
    LS), or LS and the policy trained on plans beyond the paper."""
    shown = [(e.label, e.policy) for e in entries[:2] if (e.label, "pybullet", name) in runs]
    if not shown:
        return []
    images = " ".join(f"![{label}, PyBullet]({figure(key, False, 'pybullet', name)})" for label, key in shown)
    return [images, "", f"*{' (left) and '.join(label for label, _ in shown)}{' (right)' if len(shown) > 1 else ''} "
                        f"in PyBullet. {caption}*", ""]


def _everyfigure(runs, name: str, caption: str, entries=PAPER_ENTRIES) -> str:
    """Links to the experiment's figure of every policy in both simulators."""
    per_sim = []
    for sim in SIMS:
        links = [f"[{column(key, reg)}]({figure(key, reg, sim, name)})" for label, key, reg, _, _ in entries
                 if (runs.get((label, sim, name)) or {}).get("summary") is not None]
        if links:
            per_sim.append(f"{SIM_NAMES[sim]} " + ", ".join(links))
    what = f" ({caption[0].lower() + caption[1:].rstrip('.')})" if caption else ""
    return f"Every policy's figure{what}: " + "; ".join(per_sim) + "."
