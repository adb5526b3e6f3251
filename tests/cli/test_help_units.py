"""Every command's ``--help`` says the units, frames and quaternion order of what it reads and writes (issue 14,
item 3). The table below is checked against the command tree, so a new command needs its entry."""

from __future__ import annotations

import pytest
import typer.main

from inertia.cli import main as cli_main

from ._helpers import flat, run_main

QUAT = "[w, x, y, z]"
HELP_WORDS: dict[str, list[str]] = {
    "info": ["time in s", "m/s^2", "rad/s", "uT", "Pa", QUAT, "sensor-to-world", "frame"],
    "demo": ["metres", "Z up", "m/s^2", "rad/s", "uT", QUAT, "sensor-to-world", "degrees"],
    "datasets list": ["Hz", "SI"],
    "datasets fetch": ["bytes", "no unit or frame conversion"],
    "datasets verify": ["sha256", "times are in s"],
    "orientation benchmark": ["m/s^2", "rad/s", "uT", QUAT, "sensor-to-world", "ENU", "degrees", "samples/s",
                              "6D", "9D"],
    "body show": ["metres", "Z up", "cm"],
    "body animate": ["metres", "Z up", "frames per second", "10 ms", "seconds"],
    "body export": ["centimetres", "Y up", "degrees", "1 / rate s"],
    "legagility analyze": ["s from the first sample", "deg/s", "m/s^2", "rad/s", "sensor frame"],
    "legagility simulate": ["m/s^2", "deg/s", "Hz", "s from the first sample"],
    "posture fingerprint": ["dBm", "EPSG:3857 metres", "ground metres"],
    "posture simulate": ["dBm", "m/s^2", "rad/s", "metres", "Z up", "time in s"],
    "posture train": ["dBm", "metres"],
    "posture run": ["metres", "dBm", "m/s^2", "Z up", "time in s"],
    "posture evaluate": ["cm", "metres"],
    "posture calibrate": ["dB", "cm"],
    "activity train": ["m/s^2", "dimensionless", "in s", "Hz"],
    "activity test": ["fractions (0-1)", "Hz"],
    "activity classify": ["m/s^2", "time in s"],
    "activity evaluate": ["fraction (0-1)", "in s", "m/s^2"],
    "reconstruct build-db": ["metres", "Z up", QUAT],
    "reconstruct evaluate": ["cm", "degrees", "%", "frames_per_s"],
    "reconstruct run": [QUAT, "segment-to-world", "Z up", "Pa", "centimetres", "Y up", "degrees"],
    "reconstruct experiment": ["cm", "degrees", "%"],
    "reconstruct figures": ["metres", "Z up", "cm", "degrees"],
    "reconstruct synth-inputs": [QUAT, "segment-to-world", "Z up", "in m", "in Pa"],
    "reconstruct train-peer": ["in m", "in s", "6D"],
    "body synth": ["m/s^2", "rad/s", "uT", "Pa", QUAT, "sensor-to-world", "sensor frame", "Z up", "Hz", "m, world"],
}
# its help belongs to the batch slice (issue 14 item 2), which rewrites the command
ELSEWHERE = {"orientation estimate"}


def _commands() -> list[str]:
    root = typer.main.get_command(cli_main.app)
    out = []
    for name in root.list_commands(None):
        cmd = root.get_command(None, name)
        if isinstance(cmd, cli_main._LazyGroup):
            cmd = cmd.real()
        subs = getattr(cmd, "commands", None)
        out += [f"{name} {sub}" for sub in subs] if subs else [name]
    return out


def test_every_command_has_an_entry():
    assert set(_commands()) == set(HELP_WORDS) | ELSEWHERE


@pytest.mark.parametrize("command", sorted(HELP_WORDS))
def test_help_states_units_frames_and_quaternion_order(capsys, command):
    code, out, _ = run_main(capsys, *command.split(), "--help")
    assert code == 0
    text = flat(out)
    missing = [w for w in HELP_WORDS[command] if w not in text]
    assert missing == [], text
