"""Conventions every ``shm`` command keeps: ``--version``, each option's default in ``--help``, and the progress
display on a terminal only (never with ``--json``, never when stderr is not a terminal)."""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import pytest

import service
from service.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]
RECORDING = ROOT / "sample_data" / "healthy" / "XO-0101-R_2026-11-02.mcap"


def _command_parsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    found = {"shm": parser}
    pending = [("shm", parser)]
    while pending:
        prefix, current = pending.pop()
        for action in current._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, child in action.choices.items():
                    found[f"{prefix} {name}"] = child
                    pending.append((f"{prefix} {name}", child))
    return found


def test_version_is_the_installed_package_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"shm {service.__version__}"
    assert importlib.metadata.version("crossing-shm") == service.__version__


def test_every_option_with_a_value_shows_its_default_in_help():
    parsers = _command_parsers()
    assert {"shm ingest", "shm demo", "shm diagnose", "shm keys create"} <= set(parsers)
    missing = []
    for name, parser in parsers.items():
        formatter = parser._get_formatter()
        for action in parser._actions:
            # flags are off unless given; required options and positionals have no default to show
            if not action.option_strings or action.nargs == 0 or action.required:
                continue
            text = formatter._expand_help(action) if action.help else ""
            if "default" not in text:
                missing.append(f"{name} {action.option_strings[0]}: {text!r}")
            elif action.default not in (None, [], argparse.SUPPRESS):
                assert str(action.default) in text or "default:" in text, f"{name} {action.option_strings[0]}"
    assert not missing, missing


def test_help_of_every_command_renders(capsys):
    for name in _command_parsers():
        words = name.split()[1:]
        assert main([*words, "--help"]) == 0, name
        assert "usage: " + name in capsys.readouterr().out


def _run_with_stderr_on_a_terminal(*arguments: str) -> tuple[int, str, str]:
    """Run ``python -m service ARGUMENTS`` with stderr on a pseudo-terminal, stdout on a pipe."""
    controller, terminal = pty.openpty()
    env = dict(os.environ, TERM="xterm-256color", COLUMNS="100")
    env.pop("NO_COLOR", None)
    process = subprocess.Popen([sys.executable, "-m", "service", *arguments], cwd=ROOT, env=env,
                               stdout=subprocess.PIPE, stderr=terminal, stdin=subprocess.DEVNULL)
    os.close(terminal)
    seen = bytearray()
    while True:  # read while it runs: a full terminal buffer would block the child
        ready, _, _ = select.select([controller], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(controller, 65536)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
        elif process.poll() is not None:
            break
    stdout = process.stdout.read().decode()
    code = process.wait(timeout=60)
    os.close(controller)
    return code, stdout, seen.decode(errors="replace")


@pytest.mark.timeout(120)
def test_progress_on_a_terminal_and_never_on_stdout_or_with_json():
    code, stdout, terminal = _run_with_stderr_on_a_terminal("ingest", str(RECORDING))
    assert code == 0, terminal
    assert "ingesting" in terminal and "1/1" in terminal
    assert "\x1b" not in stdout and "indicators:" in stdout

    code, stdout, terminal = _run_with_stderr_on_a_terminal("ingest", str(RECORDING), "--json")
    assert code == 0, terminal
    assert "ingesting" not in terminal
    assert stdout.startswith("{")

    piped = subprocess.run([sys.executable, "-m", "service", "ingest", str(RECORDING)], cwd=ROOT,
                           capture_output=True, text=True, timeout=60)
    assert piped.returncode == 0, piped.stderr
    assert "ingesting" not in piped.stderr and "\x1b" not in piped.stderr
