"""Body model: skeleton, motion, forward kinematics g^FK and the pose/shape split (thesis ch. 5.3), segment naming,
BVH export and stick figures.

Quick start::

    from inertia.body import Motion
    m = Motion.from_bvh("dataset-1_walk_normal_001.bvh")   # m, Z up, quaternions [w, x, y, z]
    m.orientations.shape        # (n_frames, 22, 4) segment-to-world
    m.positions.shape           # (n_frames, 22, 3) joint positions
    m.segment_index("pelvis")   # body-model names work too
    ps = m.pose_shape("pelvis") # eq. 5.8: pelvis absolute + 21 relative orientations
"""

from inertia.body.bvh_motion import bvh_text, write_bvh
from inertia.body.kinematics import (
    PoseShape,
    forward_kinematics,
    global_to_local,
    join_pose,
    local_to_global,
    pose_positions,
    split_pose,
)
from inertia.body.motion import Motion, example_motion, read_bvh_streams
from inertia.body.naming import BODY_SEGMENTS, SensorSite, body_model_map, match_joint, sensor_sites
from inertia.body.skeleton import Skeleton

__all__ = [
    "BODY_SEGMENTS",
    "Motion",
    "PoseShape",
    "SensorSite",
    "Skeleton",
    "body_model_map",
    "bvh_text",
    "example_motion",
    "forward_kinematics",
    "global_to_local",
    "join_pose",
    "local_to_global",
    "match_joint",
    "read_bvh_streams",
    "pose_positions",
    "sensor_sites",
    "split_pose",
    "write_bvh",
]
