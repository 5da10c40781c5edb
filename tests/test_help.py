"""Every `--help` prints, and every command line the help texts and the README show parses: a
documented command that the parser refuses is a broken promise to whoever copies it."""

import argparse
import re
import shlex
from pathlib import Path

import pytest

from footfall.cli import build_parser
from footfall.evaluation import walking_bar
from footfall.experiments.study.config import check_definition, parse_definition
from footfall.policies import SHIPPED

ROOT = Path(__file__).parent.parent


def _parsers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(sub-command words, parser) of the command and of every sub-command, depth first."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, path + (name,))


def _texts(parser: argparse.ArgumentParser):
    """The raw help texts of one parser: description, epilog, each option's and each sub-command's line."""
    yield parser.description or ""
    yield parser.epilog or ""
    for action in parser._actions:
        yield action.help or ""
        for choice in getattr(action, "_choices_actions", []):
            yield choice.help or ""


PARSERS = [path for path, _ in _parsers(build_parser())]
HELP_EXAMPLES = sorted({m for _, p in _parsers(build_parser()) for text in _texts(p)
                        for m in re.findall(r"`(footfall [^`]+)`", text)})
DEFINITION_EXAMPLES = sorted({m for _, p in _parsers(build_parser()) for text in _texts(p)
                              for m in re.findall(r'\b(\w+="--[^"]+")', text)})


def _help(words: tuple[str, ...], capsys) -> str:
    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args([*words, "--help"])
    assert stop.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("words", PARSERS, ids=lambda w: " ".join(("footfall",) + w))
def test_every_help_prints(words, capsys):
    """argparse %-formats option help: a lone "%" there is a traceback; in a description it is printed
    as is, so "%%" there would show."""
    text = _help(words, capsys)
    assert text.startswith("usage: " + " ".join(("footfall",) + words))
    assert "%%" not in text


def readme_commands(text: str) -> list[list[str]]:
    """The `footfall` command lines of the README's bash blocks, as words after `footfall`: lines
    continued with a backslash joined, comments dropped, each `&&`/`;`/`|` segment on its own, and
    `torchrun ... -m footfall.cli ARGS` read as `footfall ARGS`; other programs are not ours to parse."""
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
            lexer.whitespace_split = True
            segment: list[str] = []
            for word in [*lexer, ";"]:
                if word in ("&&", "||", ";", "|", "&"):
                    if segment[:1] == ["torchrun"] and "footfall.cli" in segment:
                        segment = ["footfall", *segment[segment.index("footfall.cli") + 1:]]
                    if segment[:1] == ["footfall"]:
                        commands.append(segment[1:])
                    segment = []
                else:
                    segment.append(word)
    return commands


def test_readme_commands_are_read_with_continuations_comments_and_chains():
    text = ("```bash\nfootfall train --planner ls \\\n    --iterations 5   # a comment\n"
            "pip install -e . && footfall check ls\n"
            "torchrun --nproc-per-node 2 -m footfall.cli train --num-envs 8\n"
            "tensorboard --logdir runs\n    # a comment line\n```\n")
    assert readme_commands(text) == [["train", "--planner", "ls", "--iterations", "5"], ["check", "ls"],
                                     ["train", "--num-envs", "8"]]


README_EXAMPLES = list(dict.fromkeys("footfall " + shlex.join(words)
                                     for words in readme_commands((ROOT / "README.md").read_text())))


def _parses(words: list[str]) -> None:
    """The command through the real parser, and a study's --define flags through `footfall train`'s."""
    try:
        args = build_parser().parse_args(words)
    except SystemExit as stop:  # --help exits 0; a refused command exits 2
        assert stop.code == 0, f"the parser refuses: footfall {shlex.join(words)}"
        return
    for definition in getattr(args, "define", []) if args.command == "study" else []:
        check_definition(*parse_definition(definition))


@pytest.mark.parametrize("command", HELP_EXAMPLES)
def test_every_command_in_a_help_text_parses(command, capsys):
    _parses(shlex.split(command)[1:])


@pytest.mark.parametrize("example", DEFINITION_EXAMPLES)
def test_every_configuration_in_a_help_text_is_one_train_accepts(example):
    check_definition(*parse_definition(example.replace('"', "")))


@pytest.mark.parametrize("command", README_EXAMPLES)
def test_every_command_in_the_readme_parses(command, capsys):
    _parses(shlex.split(command)[1:])


def test_there_are_examples_to_parse():
    assert len(HELP_EXAMPLES) >= 5 and DEFINITION_EXAMPLES and README_EXAMPLES


def _flat(text: str) -> str:
    return " ".join(text.split())


def test_check_help_states_the_walking_bar(capsys):
    text = _flat(_help(("check",), capsys))
    assert f"no fall under any of the {len(walking_bar.COMMANDS)} commands" in text
    for planner, limit in walking_bar.BAR_VELOCITY_MAE_MPS.items():
        assert f"{limit:g} m/s for {planner.upper()}" in text
    assert f"footstep error at 0.6 m/s at most {walking_bar.BAR_FOOTSTEP_ERROR_M:g} m" in text
    assert f"stepping in place (over --seconds, default 20 s) at most {walking_bar.BAR_STAND_DRIFT_M:g} m" in text


@pytest.mark.parametrize("words", [("check",), ("play",), ("eval", "velocity")])
def test_help_lists_every_shipped_policy(words, capsys):
    shipped = sorted(d.name for d in (ROOT / "footfall" / "policies").iterdir() if (d / "policy.pt").is_file())
    assert sorted(SHIPPED) == shipped
    assert ", ".join(SHIPPED) in _flat(_help(words, capsys))
