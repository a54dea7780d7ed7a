"""Every command the docs give runs from a fresh clone: no absolute path; the scripts, modules, test paths and
files it names exist; its ``shm`` command and options exist (a concrete command parses as the CLI would parse
it); a script's ``--help`` works and lists the options used; inline ``python -c`` code compiles; and the fast
ones (``shm --help``, ``shm contact``) are run.

Commands are the lines of code blocks and inline code that start with ``.venv/bin/``, ``python``, ``shm`` or
``bash`` (after ``$ `` and ``NAME=value`` prefixes). A line with placeholders (``FILE``, ``[--json]``, ``a|b``,
``...``) is a usage line, and inline code a mention: their command and options are checked, not their values. docs/spec/ holds the contracts,
copied verbatim, and is not checked here.
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from service.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", ROOT / "sample_data" / "README.md",
        *sorted(p for p in (ROOT / "docs").glob("*.md"))]
STARTS = re.compile(r"^(?:\$ )?(?:[A-Z][A-Z0-9_]*=\S+\s+)*(?:\.venv/bin/\S+|python3?|shm|bash)(?:\s|$)")
ASSIGNMENT = re.compile(r"^[A-Z][A-Z0-9_]*=")
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(?:\.\.\.)?$")
OPTION = re.compile(r"--[a-z][a-z0-9-]*")
# the options whose values are input files or folders that must exist
INPUT_DESTS = ("recordings", "profiles", "reference", "files", "sample_dir", "baseline", "assessment")
# pytest's options that take the next word as their value
PYTEST_VALUE_OPTIONS = {"-p", "-m", "-k", "-o", "-c", "--rootdir", "--deselect"}
# shm commands fast enough to run here (about a second each)
RUN = {"contact"}


@dataclass(frozen=True)
class Command:
    where: str
    text: str
    inline: bool  # a mention in a sentence (`shm assess --json` output) may leave out required arguments

    def __str__(self) -> str:
        return f"{self.where}: {self.text}"


def _candidates(line: str, in_block: bool) -> list[tuple[str, bool]]:
    found = [(line.strip(), False)] if in_block else []
    found += [(m.group(1).strip(), True) for m in re.finditer(r"`([^`]+)`", line)]
    return found


def _doc_commands() -> list[Command]:
    commands = []
    for path in DOCS:
        lines = path.read_text(encoding="utf-8").splitlines()
        fenced = False
        for number, line in enumerate(lines, start=1):
            if line.strip().startswith("```"):
                fenced = not fenced
                continue
            for text, inline in _candidates(line, fenced or line.startswith("    ")):
                if not STARTS.match(text):
                    continue
                follow = number
                while text.endswith("\\") and follow < len(lines):
                    text = text[:-1] + " " + lines[follow].strip()
                    follow += 1
                text = text[2:] if text.startswith("$ ") else text
                commands.append(Command(f"{path.relative_to(ROOT)}:{number}", text, inline))
    return commands


COMMANDS = _doc_commands()


def _words(command: Command) -> list[str]:
    text = command.text.replace("(etc.)", "")
    return shlex.split(text, comments=True)


def _pieces(words: list[str]) -> list[list[str]]:
    """The simple commands of a line (split at ``&&``, ``;``, ``|``), without leading assignments."""
    pieces, current = [], []
    for word in [*words, "&&"]:
        if word in ("&&", ";", "|"):
            while current and ASSIGNMENT.match(current[0]):
                current.pop(0)
            if current:
                pieces.append(current)
            current = []
        else:
            current.append(word)
    return pieces


def _is_usage(words: list[str]) -> bool:
    return any(("[" in w or "]" in w or "|" in w or w.endswith("...") or PLACEHOLDER.match(w)) for w in words)


def _parser_chain(words: list[str]) -> tuple[list[argparse.ArgumentParser], list[str]]:
    """The ``shm`` parsers the words descend through (``shm keys create`` -> three), and the words left."""
    chain = [build_parser()]
    rest = list(words)
    while rest:
        sub = next((a for a in chain[-1]._actions if isinstance(a, argparse._SubParsersAction)), None)
        if sub is None or rest[0] not in sub.choices:
            break
        chain.append(sub.choices[rest.pop(0)])
    return chain, rest


def _check_shm(command: Command, args: list[str]) -> None:
    if args and (args[0].endswith(":") or PLACEHOLDER.match(args[0])):
        return  # "shm ingest: FILE: RULE" is a message format, "shm COMMAND" a placeholder
    chain, rest = _parser_chain(args)
    if args and not args[0].startswith("-"):
        assert len(chain) > 1, f"{command}: shm has no command {args[0]!r}"
    known = {option for parser in chain for action in parser._actions for option in action.option_strings}
    for option in OPTION.findall(" ".join(rest)):
        assert option in known, f"{command}: {' '.join(['shm', *args[:1]])} has no option {option}"
    if _is_usage(args) or command.inline:
        return
    try:
        parsed = build_parser().parse_args(args)
    except SystemExit as exc:
        if exc.code == 0 and "--help" in args:
            return
        raise AssertionError(f"{command}: shm refuses these arguments") from None
    for dest in INPUT_DESTS:
        value = getattr(parsed, dest, None)
        for item in value if isinstance(value, list) else [value]:
            if item is not None and "$" not in str(item):
                assert (ROOT / str(item)).exists(), f"{command}: {item} does not exist in the repository"


@functools.cache
def _script_help(script: str) -> str:
    done = subprocess.run([sys.executable, script, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{script} --help: {done.stderr[-2000:]}"
    return done.stdout


def _check_python(command: Command, args: list[str]) -> None:
    if not args:
        return
    if args[0] == "-c":
        compile(args[1], str(command), "exec")
        return
    if args[0] == "-m":
        module, rest = args[1], args[2:]
        if module == "service":
            _check_shm(command, rest)
        elif module == "pytest":
            # the value of an option such as -p no:cacheprovider or -m 'not slow' is not a test path
            values = {i + 1 for i, word in enumerate(rest) if word in PYTEST_VALUE_OPTIONS}
            for i, word in enumerate(rest):
                if not word.startswith("-") and i not in values:
                    target = word.split("::")[0]
                    assert (ROOT / target).exists(), f"{command}: no test path {target}"
        else:
            assert importlib.util.find_spec(module) is not None, f"{command}: no module {module}"
        return
    script = args[0]
    assert (ROOT / script).is_file(), f"{command}: no script {script} in the repository"
    source = (ROOT / script).read_text(encoding="utf-8")
    compile(source, script, "exec")
    if "argparse" in source:
        usage = _script_help(script)
        for option in OPTION.findall(" ".join(args[1:])):
            assert option in usage, f"{command}: {script} has no option {option}"


def _check(command: Command) -> None:
    words = _words(command)
    for word in words:
        assert not word.startswith(("/", "~")) and "=/" not in word, f"{command}: absolute path {word!r}"
    for piece in _pieces(words):
        program, args = piece[0], piece[1:]
        if program in (".venv/bin/shm", "shm"):
            _check_shm(command, args)
        elif program in (".venv/bin/python", "python", "python3"):
            _check_python(command, args)
        elif program == "bash":
            assert (ROOT / args[0]).is_file(), f"{command}: no script {args[0]}"
        elif program.startswith(".venv/bin/"):
            assert program.rsplit("/", 1)[1] in ("pip", "alembic", "dask", "pytest"), f"{command}: {program}"


def test_no_doc_names_a_folder_of_one_machine():
    machine_path = re.compile(r"(?<![\w.:/])/(?:work|home|root|tmp|opt|usr|srv|mnt)/")
    found = [f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
             for path in DOCS for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
             if machine_path.search(line)]
    assert not found, found


def test_the_docs_hold_commands_and_the_readme_starts_with_the_install_and_demo():
    assert len(COMMANDS) > 50
    first = next(c for c in COMMANDS if c.where.startswith("README.md"))
    assert first.text == "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/shm demo"


@pytest.mark.parametrize("command", COMMANDS, ids=str)
def test_every_command_in_the_docs_is_runnable_from_a_clone(command):
    _check(command)


def _shm_arguments(piece: list[str]) -> list[str] | None:
    """The arguments of an ``shm`` command line (``shm ...`` or ``python -m service ...``), else None."""
    if piece[0] in (".venv/bin/shm", "shm"):
        return piece[1:]
    if piece[0] in (".venv/bin/python", "python", "python3") and piece[1:3] == ["-m", "service"]:
        return piece[3:]
    return None


@pytest.mark.timeout(300)
def test_the_fast_commands_run(capsys):
    ran = 0
    for command in COMMANDS:
        for piece in _pieces(_words(command)):
            args = _shm_arguments(piece)
            if command.inline or not args or _is_usage(args) or (args[0] not in RUN and args != ["--help"]):
                continue
            try:
                code = main(args)
            except SystemExit as exc:  # --help
                code = exc.code
            assert code == 0, f"{command}: {capsys.readouterr().err}"
            ran += 1
    assert ran >= 3
