"""The command line's way out (issue 12, items 5 and 6): no traceback for any input, one greppable line per error
or warning, outputs checked before the work, a closed stdout ends quietly.

Cases that depend on a real process (pipes, wrapping, the interpreter's exit) run ``python -m inertia`` as a
subprocess; the others call :func:`inertia.cli.main.main` in-process, which is what the ``inertia`` script runs.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import inertia
from inertia import Channel, SensorStream
from inertia.cli import info as info_cmd
from inertia.cli import main as cli_main
from inertia.core.errors import FileFormatError, InertiaWarning, ValidationError

SRC = Path(inertia.__file__).resolve().parents[1]


def _env(tmp_path: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("INERTIA_DEBUG", "FORCE_COLOR", "TTY_COMPATIBLE")}
    env.update(PYTHONPATH=str(SRC), INERTIA_DATA=str(tmp_path / "home"), COLUMNS="80", **extra)
    return env


def _cli(tmp_path: Path, *args: str, code: str | None = None, **env: str) -> subprocess.CompletedProcess[str]:
    """``python -m inertia ARGS`` (or ``python -c CODE ARGS``) with stdout and stderr pipes, as a script sees it."""
    cmd = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", "inertia", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=_env(tmp_path, **env), timeout=120,
                          cwd=tmp_path)


def _main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exit_info:
        cli_main.main(list(args))
    out, err = capsys.readouterr()
    return int(exit_info.value.code or 0), out, err


def _lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.strip()]


@pytest.fixture
def stream_file(tmp_path: Path) -> Path:
    s = SensorStream.regular(50.0, {"wrist.acc": Channel(np.zeros((20, 3)), "m/s^2", kind="acc"),
                                    "wrist.gyr": Channel(np.zeros((20, 3)), "rad/s", kind="gyr")})
    return s.save(tmp_path / "s.npz")


@pytest.fixture
def long_dir(tmp_path: Path) -> Path:
    """A folder whose path is over 200 characters, with spaces, rich-markup brackets and a closing tag."""
    d = tmp_path / ("a folder [bold] with [/] spaces " * 4) / "and [red]more[/red] of them"
    d.mkdir(parents=True)
    assert len(str(d)) > 200
    return d


# --- outputs are checked before the work ------------------------------------------------------------------------

@pytest.mark.parametrize("args, option, expected", [
    (["orientation", "estimate", "MISSING.npz", "--out", "{nodir}/x.npz"], "--out", "does not exist"),
    (["orientation", "estimate", "MISSING.npz", "--out", "{tmp}/x.csv"], "--out", ".npz or .parquet"),
    (["orientation", "benchmark", "--broad", "MISSING", "--json", "{nodir}/r.json"], "--json", "does not exist"),
    (["body", "synth", "MISSING.bvh", "--out", "{nodir}/imu.npz"], "--out", "does not exist"),
    (["body", "synth", "MISSING.bvh", "--out", "{tmp}"], "--out", "is a folder"),
    (["body", "export", "MISSING.bvh", "--out", "{nodir}/x.bvh"], "--out", "does not exist"),
    (["body", "show", "MISSING.bvh", "--out", "{nodir}/p.png"], "--out", "does not exist"),
    (["body", "show", "MISSING.bvh", "--out", "{tmp}/p.xyz"], "--out", "cannot draw a .xyz figure"),
    (["body", "animate", "MISSING.bvh", "--out", "{nodir}/a.gif"], "--out", "does not exist"),
    (["demo", "--out", "{file}"], "--out", "is a file"),
])
def test_an_output_location_is_refused_before_the_input_is_read(tmp_path, capsys, args, option, expected):
    # the input does not exist: an error about the output proves the output was checked first
    (tmp_path / "a_file").write_text("x")
    fill = {"nodir": str(tmp_path / "nodir"), "tmp": str(tmp_path), "file": str(tmp_path / "a_file")}
    args = [a.format(**fill) for a in args]
    code, out, err = _main(capsys, *args)
    assert code == cli_main.EXIT_ERROR
    (line,) = _lines(err)
    assert line.startswith(f"error: {option} ") and expected in line
    assert args[args.index(option) + 1] in line  # the path as given
    assert out == "" and not (tmp_path / "nodir").exists()


def test_orientation_estimate_to_a_missing_folder_is_one_line_in_a_real_process(tmp_path, stream_file, long_dir):
    out = long_dir / "no such folder" / "x.npz"
    r = _cli(tmp_path, "orientation", "estimate", str(stream_file), "--out", str(out))
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    (line,) = _lines(r.stderr)
    # the long path with its brackets is whole on one line, literally (not wrapped at 80, not eaten as markup)
    assert line == (f"error: --out {str(out)!r}: the folder {str(out.parent)!r} does not exist (create it first)")


def test_an_error_naming_a_long_path_is_not_wrapped(tmp_path, long_dir):
    missing = long_dir / "no such recording [1].npz"
    r = _cli(tmp_path, "info", str(missing))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    (line,) = _lines(r.stderr)
    assert line.startswith("error: ") and str(missing) in line


def test_outputs_are_written_whole_and_their_messages_are_literal(tmp_path, capsys, long_dir):
    from inertia.body.motion import Motion, example_motion

    bvh = example_motion(n_frames=12, rate=30.0).to_bvh(long_dir / "walk.bvh")
    for args, written in ((["body", "export", str(bvh), "--out", str(long_dir / "x [1].bvh")], "x [1].bvh"),
                          (["body", "show", str(bvh), "--out", str(long_dir / "p [1].svg")], "p [1].svg")):
        code, out, err = _main(capsys, *args)
        assert code == 0, err
        assert f"wrote {long_dir / written}" in _lines(out)[0]
        assert (long_dir / written).stat().st_size > 500
    assert (long_dir / "p [1].svg").read_text().lstrip().startswith("<?xml")  # format from the suffix, not .tmp
    assert Motion.from_bvh(long_dir / "x [1].bvh").n_frames == 12
    assert not [p for p in long_dir.iterdir() if p.name.endswith(".tmp")]


# --- inertia's errors and the unexpected ones ---------------------------------------------------------------------

def test_an_inertia_error_is_one_literal_line(tmp_path, capsys, monkeypatch):
    path = tmp_path / "[bold]x[/bold] [/]" / "f.csv"
    for exc, expected in ((FileFormatError(path, "expected 45 columns, got 3", line=7),
                           f"error: {path}, line 7: expected 45 columns, got 3"),
                          (ValidationError("rate must be > 0 Hz, got [-1]"), "error: rate must be > 0 Hz, got [-1]")):
        def boom(*_a, _exc=exc, **_k):
            raise _exc

        monkeypatch.setattr(info_cmd, "run", boom)
        code, out, err = _main(capsys, "info", str(tmp_path))
        assert (code, out, _lines(err)) == (1, "", [expected])


@pytest.mark.parametrize("exc", [ZeroDivisionError("float division by zero"), KeyError("channels"),
                                 RecursionError("maximum recursion depth exceeded"), MemoryError(),
                                 OSError("an OSError raised by code, with no errno")])
def test_an_unexpected_error_is_one_line_naming_the_file_and_a_bug(stream_file, capsys, monkeypatch, exc):
    def boom(*_a, **_k):
        raise exc

    monkeypatch.setattr(info_cmd, "run", boom)
    code, out, err = _main(capsys, "info", str(stream_file), "--json")
    assert code == cli_main.EXIT_BUG and out == ""
    (line,) = _lines(err)
    assert line.startswith(f"error: unexpected {type(exc).__name__}")
    assert str(stream_file) in line and "'inertia info'" in line and "bug" in line and "--debug" in line
    assert "Traceback" not in err


def test_debug_shows_the_traceback(stream_file, capsys, monkeypatch):
    def boom(*_a, **_k):
        return 1 / 0

    monkeypatch.setattr(info_cmd, "run", boom)
    code, _, err = _main(capsys, "--debug", "info", str(stream_file))
    assert code == cli_main.EXIT_BUG
    assert "Traceback (most recent call last)" in err and 'return 1 / 0' in err
    assert _lines(err)[-1].startswith("error: unexpected ZeroDivisionError: division by zero")
    code, _, err = _main(capsys, "info", str(stream_file), "--debug")  # appended to the failing command line
    assert code == cli_main.EXIT_BUG and "Traceback (most recent call last)" in err
    monkeypatch.setenv("INERTIA_DEBUG", "1")
    code, _, err = _main(capsys, "info", str(stream_file))
    assert code == cli_main.EXIT_BUG and "Traceback (most recent call last)" in err
    monkeypatch.delenv("INERTIA_DEBUG")
    code, _, err = _main(capsys, "info", str(stream_file))  # --debug does not stick to the next run
    assert "Traceback" not in err and len(_lines(err)) == 1


def test_an_unexpected_error_in_a_real_process(tmp_path, stream_file):
    code = ("import sys, inertia.cli.info as i\n"
            "def boom(*a, **k): return {}['channels']\n"
            "i.run = boom\n"
            "from inertia.cli.main import main\n"
            "main(sys.argv[1:])\n")
    r = _cli(tmp_path, "info", str(stream_file), code=code)
    assert r.returncode == cli_main.EXIT_BUG and r.stdout == ""
    (line,) = _lines(r.stderr)
    assert line.startswith("error: unexpected KeyError: 'channels' while running 'inertia info' on ")
    assert str(stream_file) in line
    r = _cli(tmp_path, "--debug", "info", str(stream_file), code=code)
    assert r.returncode == cli_main.EXIT_BUG and "Traceback (most recent call last)" in r.stderr


def test_os_errors_of_the_environment_name_the_file(tmp_path, capsys, monkeypatch):
    target = tmp_path / "out dir" / "x.npz"
    for exc, expected in ((OSError(errno.ENOSPC, f"could not write {str(target)!r}: no space left on the device"),
                           f"error: could not write {str(target)!r}: no space left on the device"),
                          (PermissionError(errno.EACCES, "Permission denied", str(target)),
                           f"error: Permission denied: {str(target)!r}")):
        def boom(*_a, _exc=exc, **_k):
            raise _exc

        monkeypatch.setattr(info_cmd, "run", boom)
        code, _, err = _main(capsys, "info", str(tmp_path))
        assert (code, _lines(err)) == (1, [expected])


def test_ctrl_c_is_one_line_and_130(tmp_path, capsys, monkeypatch):
    def interrupted(*_a, **_k):
        raise KeyboardInterrupt

    monkeypatch.setattr(info_cmd, "run", interrupted)
    code, out, err = _main(capsys, "info", str(tmp_path))
    assert (code, out, _lines(err)) == (130, "", ["interrupted"])


def test_usage_errors_keep_clicks_message(tmp_path, capsys):
    code, _, err = _main(capsys, "info")
    assert code == 2 and "Missing argument" in err and "Usage:" in err and "Traceback" not in err
    code, _, err = _main(capsys, "orientation", "estimate", str(tmp_path), "--nope")
    assert code == 2 and "No such option" in err
    code, out, _ = _main(capsys, "--version")
    assert code == 0 and inertia.__version__ in out


# --- a closed stdout ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("args", [["datasets", "list"], ["datasets", "list", "--json"], ["info", "{f}", "--json"],
                                  ["info", "{f}"]])
def test_a_closed_stdout_ends_quietly_with_0(tmp_path, stream_file, args):
    args = [a.format(f=stream_file) for a in args]
    proc = subprocess.Popen([sys.executable, "-m", "inertia", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=_env(tmp_path))
    proc.stdout.close()  # the reader has gone before the first write: EPIPE, every time
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 0, err
    assert err == ""


def test_piping_into_head(tmp_path, stream_file):
    script = (f"set -o pipefail; {sys.executable} -m inertia datasets list | head -1 && "
              f"{sys.executable} -m inertia info {stream_file} --json | head -1")
    r = subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=_env(tmp_path), timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "" and _lines(r.stdout)[1] == "{"


# --- warnings -----------------------------------------------------------------------------------------------------

def test_warnings_are_one_clean_line_each_and_counted(tmp_path, capsys, monkeypatch):
    def quirky(*_a, **_k):
        for k in range(5):
            warnings.warn("s01.txt: a decimal comma, read as a point", InertiaWarning, stacklevel=1)
            if k == 2:
                warnings.warn(f"{tmp_path}/[b]x[/b].csv: 3 repeated time stamps dropped", InertiaWarning,
                              stacklevel=1)
        warnings.warn("invalid value encountered in divide", RuntimeWarning, stacklevel=1)

    monkeypatch.setattr(info_cmd, "run", quirky)
    code, out, err = _main(capsys, "info", str(tmp_path))
    assert code == 0 and out == ""
    assert _lines(err) == [
        "warning: s01.txt: a decimal comma, read as a point",
        f"warning: {tmp_path}/[b]x[/b].csv: 3 repeated time stamps dropped",
        "warning: invalid value encountered in divide (RuntimeWarning)",
        "warning: s01.txt: a decimal comma, read as a point (repeated 4 more times)",
    ]
    assert "test_errors.py" not in err  # no source file and line of the warning


def test_warnings_in_a_real_process(tmp_path, stream_file):
    code = ("import sys, warnings, inertia.cli.info as i\n"
            "from inertia.core.errors import InertiaWarning\n"
            "def quirky(*a, **k):\n"
            "    for _ in range(3): warnings.warn('x.mat: 2 samples of imu_gyr are inf; set to NaN', InertiaWarning)\n"
            "i.run = quirky\n"
            "from inertia.cli.main import main\n"
            "main(sys.argv[1:])\n")
    r = _cli(tmp_path, "info", str(stream_file), code=code)
    assert r.returncode == 0, r.stderr
    assert _lines(r.stderr) == ["warning: x.mat: 2 samples of imu_gyr are inf; set to NaN",
                                "warning: x.mat: 2 samples of imu_gyr are inf; set to NaN (repeated 2 more times)"]
