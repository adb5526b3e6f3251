"""Where the reconstruction meets datasets: motion files found and read (with their dataset's labels), and the
Bandai-Namco database of issue 19. The only modules of :mod:`inertia.reconstruct` that import
:mod:`inertia.datasets`."""

from inertia.reconstruct.protocols.bandai import bandai_database
from inertia.reconstruct.protocols.files import find_motion_files, read_motion, read_motions
from inertia.reconstruct.protocols.recordings import motion_loader

__all__ = ["bandai_database", "find_motion_files", "motion_loader", "read_motion", "read_motions"]
