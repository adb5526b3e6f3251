"""Task families of the Bandai-Namco motion database (issue 19): near-duplicate task names (walking inside the turn
clips, dash beside run, bye beside wave) are held out together in the leave-one-task-family-out study."""

from __future__ import annotations

__all__ = ["FAMILIES", "task_family"]

FAMILIES: dict[str, tuple[str, ...]] = {
    "walking": ("walk", "walk-back", "walk-left", "walk-right", "walk-turn-left", "walk-turn-right"),
    "running": ("run", "dash"),
    "greeting": ("wave", "bye", "byebye", "call", "respond", "guide", "bow"),
    "raising": ("raise-up",),
    "fighting": ("punch", "kick", "slash"),
    "dancing": ("dance",),
}
"""Family -> task names; a name ending in ``-*`` in the issue (``wave-*``, ``raise-up-*``, ``dance-*``) is matched by
prefix."""


def task_family(task: str) -> str:
    """The family of a task name (``"walk-turn-left"`` -> ``"walking"``, ``"wave-both"`` -> ``"greeting"``);
    the task name itself when it belongs to no family."""
    t = task.lower()
    for fam, names in FAMILIES.items():
        for n in names:
            if t == n or (n in ("wave", "raise-up", "dance") and t.startswith(n + "-")):
                return fam
    return task
