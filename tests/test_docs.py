"""Every code block of README.md and docs/*.md runs as pasted (issue 14, item 4).

The convention for whoever writes a page (every ``docs/*.md`` is picked up automatically):

- A fence must name its language. ```` ```python ```` blocks of one page run in order in one namespace, in a fresh
  temporary working directory. ```` ```bash ```` / ```` ```sh ```` blocks: every line that starts with ``inertia ``
  (the CLI; a trailing ``\\`` continues it) runs in a temporary working directory, one test per line, after the
  block's variable assignments above it (``walk=$INERTIA_DATA/...`` or ``export NAME=value`` lines); the other lines
  (``pip``, ``pytest``, ``python benchmarks/...``) are not run here (CI runs the README's set-up and test commands).
- ```` ```console ```` (a transcript: ``$ `` prompt and output), ```` ```text ```` (a synopsis such as ``inertia
  datasets fetch NAME [--url URL]``, a folder layout) and data languages (``json``, ``toml``, ...) are never run.
- ``<!-- not run: REASON -->`` on the line just before a fence: that block is reported as skipped with REASON. For
  what needs the network (``fetch``), writes into or replaces a dataset of the data home, or runs for minutes.
- The data home is reached only through ``inertia.datasets.dataset_path("NAME")`` (python) or ``$INERTIA_DATA/NAME``
  (bash): a block or line naming a dataset that is absent is skipped, naming it. No block may change the data home
  (checked: its listing before and after).
- Refused (the test fails, saying where): a fence without a language, a placeholder (``...``, ``…``, ``[...]``, a path
  like ``.../x.bvh``, CLI words such as ``FILE``, ``DIR``, ``NAME``), a runnable ``fetch``, a runnable CLI line that
  writes into the data home, and of course any error while running (undefined names included).
"""

from __future__ import annotations

import io
import itertools
import os
import re
import shlex
import subprocess
import sys
import tokenize
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

RUN_PYTHON = {"python", "py"}
RUN_SHELL = {"bash", "sh", "shell"}
NEVER_RUN = {"console", "text", "json", "toml", "yaml", "ini", "csv", "markdown", "md", "diff"}
NOT_RUN = re.compile(r"<!--\s*not run:\s*(?P<reason>.+?)\s*-->", re.S)
FENCE = re.compile(r"^(?P<indent> {0,3})(?P<fence>```+|~~~+)(?P<info>[^`]*)$")
# placeholder words of a CLI synopsis; written as a real path or value in a runnable line
CLI_PLACEHOLDERS = re.compile(r"(?<![\w$/{-])(FILE|FILES|DIR|NAME|OUT|URL|HEX|BYTES|PATH|MANIFEST|N)(?![\w}])")
DATA_HOME_REF = re.compile(r"\$\{?INERTIA_DATA\}?/(?P<name>[\w-]+)")
ASSIGNMENT = re.compile(r"^(?:export\s+)?(?P<name>[A-Za-z_]\w*)=(?P<value>[^\s;&|`()]*)$")
VARIABLE = re.compile(r"\$\{?(\w+)\}?")
CLI_TIMEOUT_S = 600


@dataclass(frozen=True)
class Block:
    """One fenced block of a page: its language, first code line (1-based) and text."""

    page: Path
    lang: str
    line: int
    code: str
    not_run: str | None  # the reason of a ``<!-- not run: ... -->`` marker just before the fence

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def parse_blocks(page: Path, text: str | None = None) -> list[Block]:
    """The fenced blocks of a markdown page, in order."""
    lines = (page.read_text(encoding="utf-8") if text is None else text).splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, lang = m["fence"], m["info"].strip().split(" ")[0].lower()
        marker = NOT_RUN.search(_comment_before(lines, i))
        start = i + 1
        i = start
        while i < len(lines) and not lines[i].strip().startswith(fence[:3]):
            i += 1
        blocks.append(Block(page, lang, start + 1, "\n".join(lines[start:i]) + "\n",
                            " ".join(marker["reason"].split()) if marker else None))
        i += 1
    return blocks


def _comment_before(lines: list[str], i: int) -> str:
    """The HTML comment (one or more lines) that ends on the last non-blank line before line ``i``, or ``""``."""
    j = i - 1
    while j >= 0 and not lines[j].strip():
        j -= 1
    if j < 0 or not lines[j].rstrip().endswith("-->"):
        return ""
    end = j
    while j > 0 and "<!--" not in lines[j]:
        j -= 1
    return "\n".join(lines[j:end + 1])


def _data_home() -> Path:
    from inertia.datasets import data_home

    return data_home()


def _absent(names: set[str]) -> list[str]:
    from inertia.core.errors import DatasetError
    from inertia.datasets import dataset_path

    absent = []
    for name in sorted(names):
        try:
            dataset_path(name)
        except DatasetError:
            absent.append(name)
    return absent


def _skip_absent(names: set[str], where: str) -> None:
    absent = _absent(names)
    if absent:
        pytest.skip(f"{where} needs dataset(s) {', '.join(absent)}, absent from the data home {_data_home()} "
                    f"(set INERTIA_DATA; lay it out with ../shared/data/unpack.sh DIR)")


def _home_listing() -> dict[str, tuple[str, ...]]:
    """The data home's top level and each dataset folder's top level (catches an added or replaced dataset)."""
    home = _data_home()
    if not home.is_dir():
        return {}
    out = {".": tuple(sorted(os.listdir(home)))}
    for d in sorted(home.iterdir()):
        if d.is_dir():
            out[d.name] = (str(d.stat().st_ino), *sorted(os.listdir(d)))
    return out


# ----------------------------------------------------------------------------------------------- python blocks

def python_placeholders(code: str) -> list[str]:
    """Placeholders in python code: an Ellipsis ``...``, ``…``, a ``.../`` path."""
    found = []
    for tok in tokenize.generate_tokens(io.StringIO(code).readline):
        if tok.type == tokenize.OP and tok.string == "...":
            found.append(f"line {tok.start[0]}: `...`")
        elif tok.type == tokenize.STRING and re.search(r"(\.\.\.|…)/|\[\.\.\.\]", tok.string):
            found.append(f"line {tok.start[0]}: placeholder path {tok.string}")
        elif "…" in tok.string and tok.type != tokenize.COMMENT:
            found.append(f"line {tok.start[0]}: `…`")
    if re.search(r"(?<![\w.])fetch\(", re.sub(r"#.*", "", code)):
        found.append("a call of fetch(): it downloads into the data home (show it as a console line with a mirror)")
    return found


def python_datasets(code: str) -> set[str]:
    """The datasets a python block reads: quoted registry names and ``iter_<dataset>`` loaders."""
    from inertia.datasets import REGISTRY

    quoted = set(re.findall(r"""["']([\w-]+)["']""", code)) & set(REGISTRY)
    by_loader = {name for name in REGISTRY
                 if re.search(rf"\biter_{re.escape(name.split('-')[0])}\w*\(", code)}
    return quoted | by_loader


def _python_pages() -> list[Path]:
    return [p for p in PAGES if any(b.lang in RUN_PYTHON for b in parse_blocks(p))]


@pytest.mark.parametrize("page", _python_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_python_blocks_run_as_pasted(page, tmp_path, monkeypatch):
    blocks = [b for b in parse_blocks(page) if b.lang in RUN_PYTHON]
    runnable = [b for b in blocks if b.not_run is None]
    if not runnable:
        pytest.skip(f"{page.name}: every python block is marked not run: {blocks[0].not_run}")
    problems = [f"{b.where}: {p}" for b in runnable for p in python_placeholders(b.code)]
    assert not problems, "placeholders in runnable python blocks:\n" + "\n".join(problems)
    _skip_absent(set().union(*(python_datasets(b.code) for b in runnable)), page.name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    before = _home_listing()
    namespace: dict[str, object] = {"__name__": "__docs__"}
    for b in runnable:
        # padded so that a traceback's line number is the page's
        code = "\n" * (b.line - 1) + b.code
        exec(compile(code, str(b.page), "exec"), namespace)
    assert _home_listing() == before, f"{page.name}'s python blocks changed the data home {_data_home()}"


# ----------------------------------------------------------------------------------------------- CLI lines

@dataclass(frozen=True)
class CliLine:
    block: Block
    line: int
    command: str  # as pasted, for bash (``$INERTIA_DATA`` expands there)
    words: tuple[str, ...]  # shell words, comments dropped
    setup: tuple[str, ...] = ()  # the block's variable assignments before this line

    @property
    def where(self) -> str:
        return f"{self.block.page.relative_to(ROOT)}:{self.line}"


def cli_lines(block: Block) -> list[CliLine]:
    """The ``inertia ...`` command lines of a shell block (continuation lines joined, comments dropped)."""
    out: list[CliLine] = []
    setup: list[str] = []
    lines = block.code.splitlines()
    i = 0
    while i < len(lines):
        first, pieces = i, [lines[i].strip()]
        while pieces[-1].endswith("\\") and i + 1 < len(lines):
            i += 1
            pieces[-1] = pieces[-1][:-1].rstrip()
            pieces.append(lines[i].strip())
        i += 1
        text = " ".join(pieces)
        if text.split(" ", 1)[0] == "inertia":
            out.append(CliLine(block, block.line + first, text, tuple(shlex.split(text, comments=True)),
                               tuple(setup)))
        elif ASSIGNMENT.match(text):
            setup.append(text)
    return out


def expand(text: str, variables: dict[str, str]) -> str:
    """``$NAME`` and ``${NAME}`` replaced from ``variables`` (others left as they are)."""
    return VARIABLE.sub(lambda m: variables.get(m[1], m[0]), text)


def block_variables(setup: tuple[str, ...], data_home: Path) -> dict[str, str]:
    """The variables a CLI line sees: ``INERTIA_DATA`` and the block's assignments above it, expanded in order."""
    variables = {"INERTIA_DATA": str(data_home)}
    for line in setup:
        m = ASSIGNMENT.match(line)
        variables[m["name"]] = expand(m["value"], variables)
    return variables


def cli_problems(cmd: str, data_home: Path, setup: tuple[str, ...] = ()) -> list[str]:
    """Why a CLI line cannot run as pasted: placeholders, a fetch, an output into the data home."""
    words = shlex.split(cmd, comments=True)
    cmd = " ".join(words)
    problems = [f"placeholder {m!r}" for m in CLI_PLACEHOLDERS.findall(cmd)]
    if re.search(r"\[|\.\.\.|…", cmd):
        problems.append("a synopsis (`[...]`, `...`): write one real command per line, or use ```text")
    if words[1:3] == ["datasets", "fetch"]:
        problems.append("`datasets fetch` downloads: put it in a block marked <!-- not run: needs network -->")
    variables = block_variables(setup, data_home)
    expanded = [expand(w, variables) for w in words]
    for flag, value in itertools.pairwise(expanded):
        if flag in {"--out", "--json", "--markdown", "-o"}:
            target = Path(value).expanduser()
            if target.is_absolute() and (target == data_home or data_home in target.parents):
                problems.append(f"{flag} {value} writes into the data home")
    return problems


def shell_datasets(cmd: str, setup: tuple[str, ...] = ()) -> set[str]:
    """The datasets a shell line reads: ``$INERTIA_DATA/<name>`` (also through the block's variables) and a word
    that is a dataset's name (``inertia datasets verify broad``)."""
    from inertia.datasets import REGISTRY

    text = expand(cmd, block_variables(setup, Path("$INERTIA_DATA")))
    return (set(DATA_HOME_REF.findall(text)) | set(shlex.split(text, comments=True))) & set(REGISTRY)


def _cli_params() -> list:
    params = []
    for page in PAGES:
        for b in parse_blocks(page):
            if b.lang in RUN_SHELL:
                params += [pytest.param(c, id=f"{c.where}:{' '.join(c.words[1:])[:60]}") for c in cli_lines(b)]
    return params


@pytest.mark.parametrize("cli", _cli_params())
def test_cli_lines_run_as_pasted(cli, tmp_path):
    if cli.block.not_run is not None:
        pytest.skip(f"{cli.where}: not run: {cli.block.not_run}")
    home = _data_home()
    problems = cli_problems(cli.command, home, cli.setup)
    assert not problems, f"{cli.where}: {cli.command}\n  " + "\n  ".join(problems)
    _skip_absent(shell_datasets(cli.command, cli.setup), cli.where)
    env = {**os.environ, "INERTIA_DATA": str(home), "MPLBACKEND": "Agg", "COLUMNS": "120"}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT / "src"), env.get("PYTHONPATH")) if p)
    command = "; ".join((*cli.setup, shlex.quote(sys.executable) + " -m " + cli.command))
    before = _home_listing()
    done = subprocess.run(["bash", "-c", "set -euo pipefail; " + command], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=CLI_TIMEOUT_S)
    assert done.returncode == 0, (f"{cli.where}: `{cli.command}` exited {done.returncode}\n"
                                  f"stdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}")
    assert _home_listing() == before, f"{cli.where}: `{cli.command}` changed the data home {home}"


# ----------------------------------------------------------------------------------------------- every fence

def test_every_fence_names_a_known_language():
    unnamed = [f"{b.where}: ```{b.lang}" for p in PAGES for b in parse_blocks(p)
               if b.lang not in RUN_PYTHON | RUN_SHELL | NEVER_RUN]
    assert not unnamed, ("fences without a language this test knows (python/bash/sh run; console/text are never "
                         "run): say what each block is\n" + "\n".join(unnamed))


def test_docs_pages_are_found():
    names = {p.name for p in PAGES}
    assert {"README.md", "conventions.md", "datasets.md", "body.md", "sensors.md", "orientation.md"} <= names


# ----------------------------------------------------------------------------------------------- the checker itself

SAMPLE = """\
# page

```python
x = 1
```

<!-- not run: needs network -->
```bash
inertia datasets fetch dsads --base-url http://127.0.0.1:8765
```

```bash
pip install -e .
inertia info $INERTIA_DATA/broad/data_mat/01.mat \\
    --json out.json   # comment
inertia body show FILE.bvh --out pose.png
walk=$INERTIA_DATA/bandai-namco-motion/walk.bvh
inertia body show $walk --out $INERTIA_DATA/pose.png
```

<!-- not run: takes
     minutes -->
```sh
inertia orientation benchmark --broad $INERTIA_DATA/broad --json b.json
```

```
untagged
```
"""


def test_parser_reads_languages_markers_lines_and_continuations():
    blocks = parse_blocks(ROOT / "docs" / "sample.md", SAMPLE)
    assert [(b.lang, b.line, b.not_run) for b in blocks] == [
        ("python", 4, None), ("bash", 9, "needs network"), ("bash", 13, None), ("sh", 24, "takes minutes"),
        ("", 28, None)]
    lines = cli_lines(blocks[2])
    assert [(c.line, c.command) for c in lines] == [
        (14, "inertia info $INERTIA_DATA/broad/data_mat/01.mat --json out.json   # comment"),
        (16, "inertia body show FILE.bvh --out pose.png"),
        (18, "inertia body show $walk --out $INERTIA_DATA/pose.png")]
    assert lines[2].setup == ("walk=$INERTIA_DATA/bandai-namco-motion/walk.bvh",)
    assert shell_datasets(lines[2].command, lines[2].setup) == {"bandai-namco-motion"}
    assert shell_datasets("inertia --version", lines[2].setup) == set()
    assert shell_datasets("inertia datasets verify dsads --json  # not hapt", ()) == {"dsads"}
    assert "--out /home/d/pose.png writes into the data home" in cli_problems(
        lines[2].command, Path("/home/d"), lines[2].setup)
    assert block_variables(lines[2].setup, Path("/home/d"))["walk"] == "/home/d/bandai-namco-motion/walk.bvh"
    assert lines[0].words == ("inertia", "info", "$INERTIA_DATA/broad/data_mat/01.mat", "--json", "out.json")
    assert shell_datasets(lines[0].command) == {"broad"}


@pytest.mark.parametrize(("cmd", "expected"), [
    ("inertia body show FILE.bvh --out pose.png", "placeholder 'FILE'"),
    ("inertia info DIR/x.mat", "placeholder 'DIR'"),
    ("inertia datasets list | fetch NAME | verify [NAME]", "a synopsis"),
    ("inertia datasets verify dsads ...", "a synopsis"),
    ("inertia datasets fetch dsads --base-url http://127.0.0.1:8765", "`datasets fetch` downloads"),
    ("inertia orientation estimate $INERTIA_DATA/broad/a.mat --out $INERTIA_DATA/broad/est.npz", "into the data home"),
    ("inertia body export x.bvh --out /home/d/bandai-namco-motion/y.bvh", "into the data home"),
])
def test_cli_checker_refuses_what_cannot_run_as_pasted(cmd, expected):
    problems = cli_problems(cmd, Path("/home/d"))
    assert any(expected in p for p in problems), problems


def test_cli_checker_accepts_a_real_command():
    assert cli_problems("inertia orientation estimate $INERTIA_DATA/broad/a.mat --method vqf --out est.npz",
                        Path("/home/d")) == []


@pytest.mark.parametrize(("code", "expected"), [
    ('m = Motion.from_bvh(".../dataset-1_walk_normal_001.bvh")', "placeholder path"),
    ('m = Motion.from_bvh("…/walk.bvh")', "placeholder path"),
    ("virtual_imu(m, uwb_pairs=[...])", "`...`"),
    ("for s in iter_dsads():\n    ...\n", "`...`"),
    ('result = fetch("dsads", progress=print)', "fetch()"),
])
def test_python_checker_refuses_placeholders(code, expected):
    assert any(expected in p for p in python_placeholders(code)), python_placeholders(code)


def test_python_checker_finds_the_datasets_a_block_reads():
    code = 'p = dataset_path("broad") / "x.mat"\nfor s in iter_dsads(subject=1):\n    pass\nitems("qmt-fullbody")\n'
    assert python_datasets(code) == {"broad", "dsads", "qmt-fullbody"}
    assert python_placeholders(code) == []
