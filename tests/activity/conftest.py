"""Small synthetic fixtures: a DSADS-layout folder and labelled recordings with known postures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

G = 9.80665
# per activity code: the gravity direction (sensor frame) of torso, arms and legs, and the movement amplitude
POSTURES = {1: ((1, 0, 0), (1, 0, 0), (0, 0, 1), 0.05),   # sit: thigh horizontal
            2: ((1, 0, 0), (1, 0, 0), (1, 0, 0), 0.05),   # stand
            3: ((0, 0, 1), (0, 0, 1), (0, 0, 1), 0.05),   # lie on back
            4: ((0, 1, 0), (0, 1, 0), (0, 1, 0), 0.05),   # lie on side
            9: ((1, 0, 0), (1, 0, 0), (1, 0, 0), 3.0),    # walk
            10: ((1, 0, 0), (1, 0, 0), (1, 0, 0), 3.0),
            11: ((1, 0, 0), (1, 0, 0), (1, 0, 0), 3.5)}


def segment(code: int, rng: np.random.Generator, n: int = 125) -> np.ndarray:
    """One 125 x 45 DSADS segment: 5 units x (acc m/s^2, gyr rad/s, mag a.u.)."""
    torso, arm, leg, amp = POSTURES[code]
    t = np.arange(n) / 25.0
    cols = []
    for up in (torso, arm, arm, leg, leg):
        u = np.asarray(up, float) / np.linalg.norm(up)
        acc = G * u + amp * np.sin(2 * np.pi * 1.8 * t)[:, None] * np.array([1.0, 0.3, 0.2]) \
            + 0.05 * rng.standard_normal((n, 3))
        cols += [acc, 0.01 * rng.standard_normal((n, 3)), 0.5 + 0.01 * rng.standard_normal((n, 3))]
    return np.hstack(cols)


@pytest.fixture(scope="session")
def dsads_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A DSADS-layout folder: 3 subjects, the 7 activities, 4 segments each."""
    root = tmp_path_factory.mktemp("dsads")
    rng = np.random.default_rng(7)
    for code in POSTURES:
        for p in (1, 2, 3):
            d = root / "data" / f"a{code:02d}" / f"p{p}"
            d.mkdir(parents=True)
            for s in range(1, 5):
                np.savetxt(d / f"s{s:02d}.txt", segment(code, rng), delimiter=",", fmt="%.5f")
    return root


@pytest.fixture
def activity_cli(capsys):
    """A runner of ``inertia activity ARGS...`` in-process: returns ``returncode``, ``stdout``, ``stderr``."""
    from types import SimpleNamespace

    from inertia.cli import main as cli_main

    def run(*args: str) -> SimpleNamespace:
        with pytest.raises(SystemExit) as info:
            cli_main.main(["activity", *args])
        out, err = capsys.readouterr()
        return SimpleNamespace(returncode=int(info.value.code or 0), stdout=out, stderr=err)
    return run
