"""The documents hold together: every relative link and every repository file they cite exists, every
figure of the report is reachable from it, and every figure has its caption. The product's pages
(the README and docs/*.md) also name only code symbols, flags and commands that exist, and the
README stays a first page: short, narrow, in the present tense."""

import argparse
import ast
import contextlib
import functools
import importlib.util
import io
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
DOCS = sorted({*ROOT.glob("*.md"), ROOT / "report" / "README.md", ROOT / "report" / "study" / "README.md",
               *(ROOT / "docs").rglob("*.md")})
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
CODE = re.compile(r"`([^`\s]+)`")
FILE_ENDINGS = (".py", ".md", ".json", ".jsonl", ".png", ".gif", ".urdf", ".toml", ".pt", ".onnx", ".txt", ".tex")
# Folders the commands write into (git ignores them): a path there is an output, not a repository file.
OUTPUTS = tuple(line.strip().rstrip("/") + "/" for line in (ROOT / ".gitignore").read_text().splitlines()
                if line.strip().endswith("/"))


def _id(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _links(doc: Path) -> list[str]:
    return [t for t in LINK.findall(doc.read_text()) if not t.startswith(("http://", "https://", "mailto:", "#"))]


def _cited(doc: Path) -> list[str]:
    """Code spans that name a repository path: a file by its ending, or a path into one of the
    repository's top-level folders; placeholders (DIR/..., policies/NAME) and outputs are not files."""
    tops = {p.name for p in ROOT.iterdir() if p.is_dir() and not p.name.startswith(".")}
    out = []
    for span in CODE.findall(doc.read_text()):
        first = span.split("/")[0]
        placeholder = any(re.fullmatch(r"[A-Z_]+", part) for part in span.split("/"))
        in_history = re.match(r"[0-9a-f]{7,40}:", span)  # REV:PATH, what `git show REV:PATH` prints
        if "/" not in span or span.startswith(OUTPUTS) or placeholder or "<" in span or in_history:
            continue
        if span.rstrip("/").endswith(FILE_ENDINGS) or first in tops or first == "shared":
            out.append(span)
    return out


def _exists(doc: Path, path: str) -> bool:
    """Relative to the document, to the repository, or to the package (as `planners/ls.py` is cited)."""
    path = path.split("#")[0]
    return any(list(base.glob(path)) if "*" in path else (base / path).exists()
               for base in (doc.parent, ROOT, ROOT / "footfall"))


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_every_relative_link_exists(doc):
    missing = [t for t in _links(doc) if not _exists(doc, t)]
    assert not missing, f"{_id(doc)} links to what is not there: {missing}"


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_every_cited_repository_file_exists(doc):
    missing = [t for t in _cited(doc) if not _exists(doc, t)]
    assert not missing, f"{_id(doc)} cites what the repository does not hold: {missing}"


def test_cited_paths_are_told_from_placeholders_and_outputs(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("`footfall/io.py`, `shared/specs/bruce.md`, `footfall/policies/ls`, `DIR/README.md`, "
                   "`footfall/policies/NAME`, `runs/ls/checkpoint.pt`, `--out report`, `report/*/velocity.json`, "
                   "`8a80684:checkpoints/ls/checkpoint.pt`")
    assert _cited(doc) == ["footfall/io.py", "shared/specs/bruce.md", "footfall/policies/ls", "report/*/velocity.json"]
    assert [_exists(doc, p) for p in _cited(doc)] == [True, False, True, True]


@pytest.mark.parametrize("report", [ROOT / "report", ROOT / "report" / "study"], ids=_id)
def test_every_figure_of_the_report_is_reachable_and_has_a_caption(report):
    """Each PNG the report wrote is linked from its README, and each image there is followed by
    its one-line caption (an italic line)."""
    readme = report / "README.md"
    linked = {(report / t).resolve() for t in _links(readme)}
    from footfall.experiments.report.runs import STUDY_FOLDERS
    nested = {report / folder for folder in STUDY_FOLDERS.values()}  # a study's figures are its own README's
    unreached = [_id(p) for p in report.rglob("*.png")
                 if not nested & set(p.parents) and p.resolve() not in linked]
    assert not unreached, f"figures {_id(readme)} does not reach: {unreached}"
    lines = readme.read_text().splitlines()
    for k, line in enumerate(lines):
        if line.startswith("!["):
            caption = next((x for x in lines[k + 1:] if x.strip()), "")
            assert re.fullmatch(r"\*[^*].*\*", caption), f"{_id(readme)}: no caption after {line}"


# --- the product's pages: the README and docs/*.md (docs/notes/ are dated records, their commands of their day)

README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
README_MAX_LINES, README_MAX_WIDTH = 250, 120
# What a code span may stand for without being code: the commands' placeholders.
PLACEHOLDERS = {"NAME": "ls", "PATH": "bruce", "DIR": "out", "FILE": "out/x.json", "CHECKPOINT": "x/checkpoint.pt",
                "EXPERIMENT": "velocity", "PLANNER": "ls", "POLICY": "ls", "RUN": "runs/x", "HOST": "localhost",
                "N": "2", "K": "1", "S": "1", "P": "ls", "OUT": "out", "SIM": "mujoco"}
SYMBOL = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*(?:\(\))?")
FENCE = re.compile(r"```(\w*)\n(.*?)```", re.S)


def test_the_readme_is_a_first_page_short_and_narrow():
    lines = README.read_text().splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines, at most {README_MAX_LINES}"
    wide = [k + 1 for k, line in enumerate(lines) if len(line) > README_MAX_WIDTH]
    assert not wide, f"README.md rows wider than {README_MAX_WIDTH} characters: lines {wide}"


def _narration(text: str) -> list[str]:
    """Dates, commit hashes and the words of a story told over time, outside link targets."""
    prose = re.sub(r"\]\([^)]*\)", "]", text)
    found = re.findall(r"\b20\d\d-\d\d-\d\d\b", prose)
    found += re.findall(r"\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b", prose)
    found += re.findall(r"\b(?:earlier|before|today's|yet)\b", prose, flags=re.I)
    return found


def test_the_readme_tells_no_history():
    assert _narration(README.read_text()) == []


def test_narration_is_told_from_the_present():
    text = ("Before 2026-12-21 (commit e249906) the earlier LS, today's defaults; not yet. "
            "[note](docs/notes/2026-12-21-kl-target.md) checks 250 lines, seed 1, `deadbeef` ok.")
    assert _narration(text) == ["2026-12-21", "e249906", "Before", "earlier", "today's", "yet"]


@functools.lru_cache(maxsize=1)
def _definitions() -> dict[str, set[str]]:
    """Per package file (relative to the repository): the names it defines (modules, classes,
    functions, module and class attributes, dataclass fields) and the identifiers its string
    constants are (metadata keys)."""
    out = {}
    for path in (ROOT / "footfall").rglob("*.py"):
        names = {path.stem, *(p.name for p in path.relative_to(ROOT).parents)}
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                names.add(node.name)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.add(node.id)
            elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                names.add(node.attr)
            elif isinstance(node, ast.arg):
                names.add(node.arg)
            elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.isidentifier():
                names.add(node.value)
        out[str(path.relative_to(ROOT))] = names
    return out


def _module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):  # a part of it is not a package
        return False


def _external(name: str) -> bool:
    first = name.split(".")[0]
    return first != "footfall" and _module(first)


def _is_symbol(span: str) -> bool:
    """A code span that names code: CamelCase, CONSTANT, snake_case, dotted or called, and not a
    file, a placeholder or a plain lower-case word (a value such as `ls` or `auto`)."""
    if not SYMBOL.fullmatch(span) or span in PLACEHOLDERS or span.endswith(FILE_ENDINGS):
        return False
    bare = span.removesuffix("()")
    return "_" in bare or "." in bare or span.endswith("()") or any(c.isupper() for c in bare)


def _defined(symbol: str, module: str | None = None) -> bool:
    """Each dotted part defined in the package (in `module` when given), a footfall module, or an
    outside library's (torch.distributed)."""
    name = symbol.removesuffix("()")
    if _external(name):
        return True
    if name.startswith("footfall.") and _module(name):
        return True
    defs = _definitions()
    if module is not None:
        first = name.split(".")[0]
        if first not in defs.get(module, set()):
            return False
    known = set().union(*defs.values())
    return all(part in known for part in name.split("."))


def _symbols(text: str) -> list[tuple[str, str | None]]:
    """(symbol, the file it is said to be in) for each symbol span; a symbol names its file when the
    two stand together: `file.py` (`SYMBOL` ...) or `SYMBOL` (`file.py` ...) or `SYMBOL` in `file.py`."""
    out = []
    for match in re.finditer(r"`([^`\n]+)`", text):
        span = match.group(1)
        if not _is_symbol(span):
            continue
        before, after = text[max(0, match.start() - 80):match.start()], text[match.end():match.end() + 80]
        near = (re.search(r"`([\w/]+\.py)`,?\s*\(?$", before) or re.match(r"\s*(?:\(|,|in)\s*`([\w/]+\.py)`", after))
        module = near.group(1) if near else None
        if module is not None and not module.startswith("footfall/"):
            module = "footfall/" + module
        out.append((span, module))
    return out


@functools.lru_cache(maxsize=1)
def _parser() -> argparse.ArgumentParser:
    from footfall.cli import build_parser
    return build_parser()


def _subparsers(parser: argparse.ArgumentParser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _subparsers(sub)


@functools.lru_cache(maxsize=1)
def _flags() -> frozenset[str]:
    return frozenset(s for p in _subparsers(_parser()) for a in p._actions for s in a.option_strings)


def _flag_exists(flag: str) -> bool:
    """A flag of some footfall command; `--ls.*`, `--rewards.NAME` and `--NAME.*` stand for a family."""
    pattern = re.sub(r"\\\*|[A-Z][A-Z_]*", lambda m: ".+" if m.group() == "\\*" else "[\\w-]+",
                     re.escape(flag.split("=")[0]))
    return any(re.fullmatch(pattern, f) for f in _flags())


def _commands(text: str) -> list[str]:
    """The whole footfall commands of a page: the lines of its shell blocks that run footfall."""
    lines = []
    for lang, body in FENCE.findall(text):
        if lang in ("bash", "sh", ""):
            lines += body.replace("\\\n", " ").splitlines()
    out = []
    for line in lines:
        for part in re.split(r"\s*&&\s*", re.sub(r"\s+#.*$", "", line).strip()):
            if re.match(r"(footfall |python3? -m footfall\.|torchrun .*-m footfall\.cli )", part):
                out.append(part)
    return out


def _argv(command: str) -> list[str] | None:
    """A command's footfall arguments with its placeholders filled and its options taken once
    (`[--sim pybullet]`, `pybullet|mujoco`); None for a module run with `python -m`."""
    command = re.sub(r"\[([^\]]*)\]", r"\1", command).split(" > ")[0]
    words = shlex.split(command)
    if words[0] == "torchrun":
        words = ["footfall"] + words[words.index("footfall.cli") + 1:]
    elif words[0].startswith("python"):
        return None
    filled = []
    for w in words[1:]:
        w = w.split("|")[0] if "|" in w and not w.startswith("-") else w
        filled.append(PLACEHOLDERS.get(w, w))
    return filled


def _mentions(text: str) -> list[str]:
    """Commands named in the prose (`footfall check --require-bar`): a command and some of its options."""
    return [s for s in re.findall(r"`([^`\n]+)`", text) if s.startswith(("footfall ", "python -m footfall"))]


def _mention_holds(argv: list[str]) -> str:
    """'' when argv's subcommands exist and each of its flags is theirs, else what is missing."""
    parser = _parser()
    for k, word in enumerate(argv):
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if word.startswith("-") or not subs or word not in subs[0].choices:
            rest = argv[k:]
            break
        parser = subs[0].choices[word]
    else:
        rest = []
    own = {s for a in parser._actions for s in a.option_strings}
    missing = [w for w in rest if w.startswith("--") and w.split("=")[0] not in own]
    return f"{parser.prog} has no {', '.join(missing)}" if missing else ""


def _parses(argv: list[str]) -> str:
    """'' when the footfall parser takes argv, else its complaint."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            _parser().parse_args(argv)
        except SystemExit as exit:
            return "" if exit.code == 0 else err.getvalue().strip().splitlines()[-1]
    return ""


@pytest.mark.parametrize("doc", PAGES, ids=_id)
def test_every_symbol_a_page_names_is_defined(doc):
    missing = [f"{s} (in {m})" if m else s for s, m in _symbols(doc.read_text()) if not _defined(s, m)]
    assert not missing, f"{_id(doc)} names what the code does not define: {missing}"


@pytest.mark.parametrize("doc", PAGES, ids=_id)
def test_every_flag_a_page_names_exists(doc):
    spans = re.findall(r"`([^`\n]+)`", doc.read_text())
    prose = [s for s in spans if not s.startswith(("footfall ", "python"))]  # commands: the test below
    flags = {f for s in prose for f in re.findall(r"(?<![\w-])--[\w.*-]+", s)}
    missing = sorted(f for f in flags if not _flag_exists(f))
    assert not missing, f"{_id(doc)} names flags no footfall command has: {missing}"


@pytest.mark.parametrize("doc", PAGES, ids=_id)
def test_every_command_a_page_shows_parses(doc):
    bad = []
    # shown commands must parse; commands named in prose need only their subcommand and flags
    for commands, check in ((_commands(doc.read_text()), _parses), (_mentions(doc.read_text()), _mention_holds)):
        for command in commands:
            argv = _argv(command)
            if argv is None:
                module = shlex.split(command)[2]
                if not _module(module):
                    bad.append(f"{command}: no module {module}")
            elif (complaint := check(argv)):
                bad.append(f"{command}: {complaint}")
    assert not bad, f"{_id(doc)} shows commands footfall does not take: {bad}"


def test_the_checks_tell_a_wrong_symbol_flag_and_command():
    text = ("`footfall/controller/observations.py` (`TERMS`: the layout), `_BODY_TERMS`, `terms()`, `ls`, "
            "`Policy.planner_config`, `NoSuchThing`, `--ls.*`, `--ppo.desired-kl`, `--no-such-flag`")
    assert [(s, m) for s, m in _symbols(text) if not _defined(s, m)] == [
        ("TERMS", "footfall/controller/observations.py"), ("NoSuchThing", None)]
    assert [_flag_exists(f) for f in ("--ls.*", "--ppo.desired-kl", "--rewards.NAME", "--no-such-flag")] == [
        True, True, True, False]
    assert _parses(_argv("footfall check NAME [--sim pybullet] --json FILE")) == ""
    assert "invalid choice" in _parses(_argv("footfall eval walk --policy ls"))
    assert _commands("```bash\nfootfall train --planner ls   # the defaults\npip install x && footfall bench\n```") == [
        "footfall train --planner ls", "footfall bench"]
    assert _mention_holds(["check", "--require-bar"]) == ""
    assert _mention_holds(["check", "--until-bar"]) == "footfall check has no --until-bar"


def test_the_readmes_walking_bar_table_is_the_committed_checks():
    """Its figures are docs/check_*.json's (`footfall check NAME [--sim pybullet] --json FILE`)."""
    import json
    columns = [json.loads((ROOT / "docs" / f"check_{name}.json").read_text())
               for name in ("ls", "ls_pybullet", "lipm", "lipm_pybullet")]
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[3:-1]]
            for line in README.read_text().splitlines() if line.startswith("| ")}
    for label, key, fmt in (("per-step velocity MAE at 0.5 m/s [m/s]", "velocity_mae_mps", ".3f"),
                            ("mean footstep error at 0.6 m/s [m]", "footstep_error_m", ".3f"),
                            ("drift while stepping in place [m]", "stand_drift_m", ".2f")):
        values = [next(c["value"] for c in check["walking_bar"] if c["key"] == key) for check in columns]
        assert rows[label] == [format(v, fmt) for v in values], label
    falls = [sum(c["key"].startswith("fell/") and not c["passed"] for c in check["walking_bar"]) for check in columns]
    assert rows["falls, ten commands"] == ["none" if n == 0 else str(n) for n in falls]


def test_the_readmes_paper_answer_is_the_committed_studys_claims():
    """Its summary is claims_summary of report/study/study.json, the study the report's claims
    table is drawn from, line for line."""
    import json
    from footfall.experiments.claims.markdown import claims_summary
    study = json.loads((ROOT / "report" / "study" / "study.json").read_text())
    section = README.read_text().split("## The paper's answer", 1)[1].split("\n## ", 1)[0]
    words = " ".join(section.split())  # the README wraps the lines
    missing = [line for line in claims_summary(study) if " ".join(line.split()) not in words]
    assert not missing, f"README.md's paper's answer lacks: {missing}"


TIME_TO_WALK_RUNS = {"LS": ("checkpoints/study/ls/seed_0", "checkpoints/time_to_walk/ls/seed_1",
                            "checkpoints/study/ls/seed_2"),
                     "LIPM": tuple(f"checkpoints/time_to_walk/lipm/seed_{s}" for s in range(3))}


def _first_passes(runs) -> list[float]:
    """Each committed run's samples at its first walking-bar pass."""
    from footfall.training.curves import first_bar_pass, read_progress

    return [first_bar_pass(read_progress(ROOT / run))["samples"] for run in runs]


def _assert_minutes_at_rate(samples: float, minutes: float, rate_ksps: float):
    """minutes are samples at the rate as printed, to its 0.1k samples/s and to the minute's 0.1."""
    rate = rate_ksps * 1e3
    assert samples / (rate + 50) / 60 - 0.05 <= minutes <= samples / (rate - 50) / 60 + 0.05


@pytest.mark.parametrize("planner", TIME_TO_WALK_RUNS)
def test_the_readmes_time_to_walk_is_the_median_of_the_committed_runs(planner):
    """The README's samples, and minutes at its benched rate, are the committed runs' first passes."""
    import statistics

    samples = statistics.median(_first_passes(TIME_TO_WALK_RUNS[planner]))
    text = README.read_text()
    rate = float(re.search(r"minutes at ([\d.]+)k samples/s", text).group(1))
    row = re.search(rf"^\| {planner} \| ([\d.]+) M \| ([\d.]+) \|$", text, re.M)
    assert row and float(row.group(1)) == round(samples / 1e6, 2)
    _assert_minutes_at_rate(samples, float(row.group(2)), rate)


BERKELEY_HUMANOID_RUNS = {planner: tuple(f"checkpoints/berkeley_humanoid/{planner.lower()}_seed_{s}" for s in range(3))
                          for planner in ("LS", "LIPM")}


@pytest.mark.parametrize("planner", BERKELEY_HUMANOID_RUNS)
def test_the_readmes_berkeley_humanoid_time_to_walk_is_the_median_of_its_committed_runs(planner, berkeley):
    """The Another robot section's median and range of seeds 0-2, and its minutes at the robot's
    benched rate, are the committed runs' first passes (read against the robot's scaled bar)."""
    import statistics

    passes = _first_passes(BERKELEY_HUMANOID_RUNS[planner])
    section = README.read_text().split("## Another robot", 1)[1].split("\n## ", 1)[0]
    words = " ".join(section.split())  # the README wraps the lines
    assert "median (range) of seeds 0-2" in words
    rate = float(re.search(r"at the ([\d.]+)k samples/s of `footfall bench --robot berkeley_humanoid", words).group(1))
    said = re.search(rf"{planner} ([\d.]+) M samples \(([\d.]+)-([\d.]+) M\), ([\d.]+) min", words)
    assert said, f"README.md's Another robot gives no median of {planner}'s three seeds"
    median = statistics.median(passes)
    assert [float(x) for x in said.groups()[:3]] == [round(x / 1e6, 2) for x in (median, min(passes), max(passes))]
    _assert_minutes_at_rate(median, float(said.group(4)), rate)
