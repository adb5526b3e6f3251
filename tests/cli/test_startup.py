"""``inertia --help`` / ``--version`` start without numpy, scipy or matplotlib: the command groups are imported
when they run, ``import inertia`` imports the stream container on first use. (Times are measured by
``benchmarks/cli_startup.py``, not here.)"""

from __future__ import annotations

import importlib

import pytest

from inertia.cli import main as cli_main

from ._helpers import run_python

HEAVY = ("numpy", "scipy", "matplotlib", "pandas", "pyarrow")
GROUP_MODULES = tuple(f"inertia.cli.{m}" for m, _, _ in cli_main.GROUPS)


def _imported_after(tmp_path, code: str) -> set[str]:
    """The heavy and command-group modules imported after ``code`` ran (on stderr's last line: the code may print)."""
    probe = (f"import sys\n{code}\n"
             f"print('imported:', *(m for m in {HEAVY + GROUP_MODULES!r} if m in sys.modules), file=sys.stderr)")
    r = run_python(tmp_path, "-c", probe)
    assert r.returncode == 0, r.stderr
    last = r.stderr.splitlines()[-1].split()
    assert last[0] == "imported:", r.stderr
    return set(last[1:])


@pytest.mark.parametrize("code", [
    "import inertia",
    "import inertia.cli.main",
    "import inertia.cli.console",
    "from inertia import ValidationError, __version__",
])
def test_imports_stay_light(tmp_path, code):
    assert _imported_after(tmp_path, code) == set()


@pytest.mark.parametrize("args", [["--help"], ["--version"], []])
def test_help_and_version_import_no_command_group(tmp_path, args):
    code = ("from inertia.cli.main import main\n"
            f"try:\n    main({args!r})\nexcept SystemExit:\n    pass")
    assert _imported_after(tmp_path, code) == set()


def test_a_group_is_imported_when_it_runs(tmp_path):
    code = ("from inertia.cli.main import main\n"
            "try:\n    main(['body', '--help'])\nexcept SystemExit:\n    pass")
    got = _imported_after(tmp_path, code)
    assert "inertia.cli.body" in got and "inertia.cli.orientation" not in got and "scipy" not in got


def test_the_stream_container_is_still_there_on_first_use(tmp_path):
    r = run_python(tmp_path, "-c", "import sys, inertia; assert 'numpy' not in sys.modules; "
                                   "print(inertia.SensorStream.__module__, 'SensorStream' in dir(inertia))")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["inertia.core.stream", "True"]


def test_an_unknown_attribute_is_an_attribute_error():
    import inertia

    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        inertia.Nope  # noqa: B018


@pytest.mark.parametrize(("module", "name", "help_text"), cli_main.GROUPS)
def test_the_listed_help_is_the_groups_own(module, name, help_text):
    """The root lists each group with the help of GROUPS without importing it: it must be the group's own."""
    assert importlib.import_module(f"inertia.cli.{module}").app.info.help == help_text


def test_the_root_help_lists_every_group(capsys):
    from ._helpers import run_main

    code, out, _ = run_main(capsys, "--help")
    assert code == 0
    for _, name, help_text in cli_main.GROUPS:
        assert name in out and help_text.split()[0] in out
    assert "--install-completion" in out and "--show-completion" in out


@pytest.mark.parametrize(("words", "cword", "expected"), [
    ("inertia bo", 1, ["body"]),
    ("inertia body s", 2, ["show", "synth"]),
    ("inertia datasets ", 2, ["list", "fetch", "verify"]),
    ("inertia orientation bench", 2, ["benchmark"]),
])
def test_shell_completion_reaches_into_lazy_groups(tmp_path, words, cword, expected):
    r = run_python(tmp_path, "-m", "inertia",
                   env={"_INERTIA_COMPLETE": "complete_bash", "COMP_WORDS": words, "COMP_CWORD": str(cword)})
    assert r.returncode == 0, r.stderr
    assert sorted(r.stdout.split()) == sorted(expected)


def test_version_starts_without_rich(tmp_path):
    code = ("import sys\nfrom inertia.cli.main import main\n"
            "try:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
            "print('rich loaded:', 'rich' in sys.modules, file=sys.stderr)")
    r = run_python(tmp_path, "-c", code)
    assert r.returncode == 0 and r.stdout == f"inertia {cli_main.inertia.__version__}\n"
    assert r.stderr.splitlines()[-1] == "rich loaded: False"


def test_the_consoles_are_made_once_and_shared():
    from inertia.cli import console as shared

    assert cli_main.console is shared.console and cli_main.err_console is shared.err_console
    assert shared.console is not shared.err_console and shared.err_console.stderr


def _imports_of_main() -> set[tuple[str, str]]:
    """(module file, enclosing function or '<module>') of every import of inertia.cli.main in the group modules."""
    import ast
    from pathlib import Path

    import inertia.cli

    found = set()
    for path in sorted(Path(inertia.cli.__file__).parent.glob("*.py")):
        if path.name == "main.py":
            continue
        tree = ast.parse(path.read_text())
        scopes = [(tree, "<module>")]
        while scopes:
            node, scope = scopes.pop()
            for child in ast.iter_child_nodes(node):
                inner = child.name if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef) else scope
                if isinstance(child, ast.ImportFrom) and child.module == "inertia.cli.main":
                    found.add((path.name, scope))
                elif isinstance(child, ast.ImportFrom) and child.module == "inertia.cli" and any(
                        a.name == "main" for a in child.names):
                    found.add((path.name, scope))
                scopes.append((child, inner))
    return found


def test_no_group_module_imports_main():
    """The shared console lives in inertia.cli.console: main imports the groups, never the other way round.
    ``orientation estimate`` (the batch slice's) still takes its helpers from main inside the function; it can
    import them from inertia.cli.console instead."""
    assert _imports_of_main() <= {("orientation.py", "estimate")}
