"""The ``releq`` command sits in the upper layer and builds its parser without heavy imports."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.cli import COMMANDS, build_parser

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
HEAVY = ("agents.evaluation", "stable_baselines3", "torch", "gymnasium", "matplotlib", "numba")


def _fresh(code: str) -> list[str]:
    """Run ``code`` in a fresh interpreter; the heavy modules it left in ``sys.modules``."""
    probe = (
        f"import sys\n{code}\nprint('\\n@@', ' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    return done.stdout.rsplit("\n@@", 1)[1].split()


def test_the_command_is_not_in_the_core_package() -> None:
    assert importlib.util.find_spec("releq_gym.cli") is None
    scripts = re.search(
        r"^\[project\.scripts\]\n(.*?)(?:^\[|\Z)", PYPROJECT.read_text(), re.M | re.S
    )
    assert scripts is not None
    assert 'releq = "experiments.cli:main"' in scripts.group(1).splitlines()
    script = Path(sys.executable).with_name("releq")  # the installed console script
    assert "from experiments.cli import main" in script.read_text()


def test_building_the_whole_parser_loads_nothing_heavy() -> None:
    assert _fresh("from experiments.cli import build_parser\nbuild_parser()") == []


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_help_of_a_command_loads_nothing_heavy(command: str) -> None:
    code = (
        "from experiments.cli import main\n"
        "try:\n"
        f"    main([{command!r}, '--help'])\n"
        "except SystemExit:\n"
        "    pass"
    )
    assert _fresh(code) == []


def test_parsing_one_command_imports_only_its_module() -> None:
    code = (
        "from experiments.cli import main\n"
        "try:\n"
        "    main(['train', '--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "others = ('experiments.benchmark', 'experiments.commands.evaluate', 'experiments.tune')\n"
        "assert not [m for m in others if m in sys.modules], sys.modules.keys()"
    )
    assert _fresh(code) == []


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_registered_command_has_the_interface(command: str) -> None:
    module = importlib.import_module(COMMANDS[command][0])
    assert callable(module.add_arguments)
    assert callable(getattr(module, "run", None) or module.run_from_args)
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)  # adds its flags to a plain parser as well


def test_agent_choices_come_from_the_registry() -> None:
    from agents.registry import AGENT_NAMES, SB3_ALGOS, agent_options

    parser = build_parser(["train", "evaluate"])
    subparsers = next(
        a for a in parser._actions if isinstance(a, argparse._SubParsersAction)
    ).choices
    evaluate = {a.dest: a for a in subparsers["evaluate"]._actions}
    assert tuple(evaluate["agent"].choices) == AGENT_NAMES
    flags = {flag for a in subparsers["evaluate"]._actions for flag in a.option_strings}
    assert set(agent_options()) <= flags
    train = {a.dest: a for a in subparsers["train"]._actions}
    assert tuple(train["algo"].choices) == SB3_ALGOS


def test_python_dash_m_experiments_runs_the_cli() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "experiments", "--help"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0
    for command in COMMANDS:
        assert command in done.stdout
