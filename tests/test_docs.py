"""The documents hold together: every relative link and every repository file they cite exists, every
figure of the report is reachable from it, and every figure has its caption."""

import re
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
        if "/" not in span or span.startswith(OUTPUTS) or placeholder or "<" in span:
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
                   "`footfall/policies/NAME`, `runs/ls/checkpoint.pt`, `--out report`, `report/*/velocity.json`")
    assert _cited(doc) == ["footfall/io.py", "shared/specs/bruce.md", "footfall/policies/ls", "report/*/velocity.json"]
    assert [_exists(doc, p) for p in _cited(doc)] == [True, False, True, True]


@pytest.mark.parametrize("report", [ROOT / "report", ROOT / "report" / "study"], ids=_id)
def test_every_figure_of_the_report_is_reachable_and_has_a_caption(report):
    """Each PNG the report wrote is linked from its README, and each image there is followed by
    its one-line caption (an italic line)."""
    readme = report / "README.md"
    linked = {(report / t).resolve() for t in _links(readme)}
    nested = report / "study"  # the study's figures are its own README's
    unreached = [_id(p) for p in report.rglob("*.png") if nested not in p.parents and p.resolve() not in linked]
    assert not unreached, f"figures {_id(readme)} does not reach: {unreached}"
    lines = readme.read_text().splitlines()
    for k, line in enumerate(lines):
        if line.startswith("!["):
            caption = next((x for x in lines[k + 1:] if x.strip()), "")
            assert re.fullmatch(r"\*[^*].*\*", caption), f"{_id(readme)}: no caption after {line}"
