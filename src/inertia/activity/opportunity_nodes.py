"""The thesis's OPPORTUNITY nodes (fig. 3.1) and node configurations (ch. 3.3.1, fig. 3.7), mapped to the data.

Fig. 3.1 numbers 21 body-worn nodes; it is an image, and so is fig. 3.7 (which nodes each of the 38
configurations uses). What the text states, and what is reconstructed here from it and from the ``.dat`` column
layout (``column_names.txt``, read by :mod:`inertia.io.opportunity`):

Stated in the text (ch. 3.2.2, 3.3.1, 3.3.2)
    node 1 is the thigh (the p-feature "along the femur"), node 7 the tibia; nodes 7, 1, 2, 6 are "the nodes of
    the main vertical segment of the human body" (p- and dev-feature), 13 "a second node for the back", 19 and 21
    the feet (dev-feature only); nodes 13 to 21 carry gyroscopes and magnetometers. Configuration 1's features
    are ``{1p, 2p, 6p, 7p, 1d, 2d, 6d, 7d, 13d, 19d, 21d}``; configuration 22 is nodes ``{1, 2, 13, 19, 21}``
    with 7 features; configurations 15-18 and 21 are the ones without node 1; 31 has neither foot; 1-31 use at
    most 7 nodes and only accelerometers; 32-38 use more nodes (baselines only), 34 all 21 nodes with
    gyroscope and magnetometer means at nodes 13-21 (F = 113), 35 adds gyroscope and magnetometer at node 13,
    36 the gyroscope at 13, 37 and 38 the magnetometer at 13.

Reconstructed (the numbering follows the order of the sensors in ``column_names.txt``)
    The 12 body accelerometers in column order are RKN^ (above the right knee: the thigh), HIP, LUA^, RUA_, LH,
    BACK, RKN_ (below the right knee: the tibia), RWR, RUA^, LUA_, LWR, RH. Numbered 1-12 in that order, node 1
    is the thigh, 7 the tibia and 2, 6 the hip and back: exactly the text's vertical nodes, which is why the
    order is taken for the numbering. Nodes 13-21 are the IMUs in column order: BACK (13: the text's second back
    node), RUA, RLA, LUA, LLA, then the two shoes, each counted twice to reach the text's 21 nodes: its
    navigation-frame acceleration (18, 20) and its body-frame acceleration (19, 21: the feet nodes). That the
    shoes are 19 and 21 is stated; which shoe is which and the double count are not.

    The thesis's F = 113 of configuration 34 is every body-worn sensor column of the ``.dat`` files except the
    Xsens quaternions (12 x 3 accelerometer + 5 x 9 IMU + 2 x 16 shoe values), which supports reading 34 as
    "all body sensors"; its own rule (6 gyroscope/magnetometer means at each of nodes 13-21) would give 117.

    Configurations 1-31 are built by one rule that meets every stated fact (:func:`threshold_configurations`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["CONFIGURATIONS", "NODES", "THESIS_NODES", "Configuration", "OpportunityNode", "configuration",
           "node_kinds", "threshold_configurations"]


@dataclass(frozen=True)
class OpportunityNode(ResultMixin):
    """One node of fig. 3.1.

    Attributes
    ----------
    number
        The node's number in fig. 3.1 (1-21).
    channel
        The acceleration channel of :func:`inertia.io.opportunity.read_opportunity_dat` it reads (m/s^2).
    body_part
        Where it is worn.
    certainty
        ``"stated"`` (the text names the body part and the data has one sensor there), ``"rule"`` (follows from
        the text's rules, the exact number from the column order) or ``"reconstructed"`` (column order only).
    note
        Why.
    """

    number: int
    channel: str
    body_part: str
    certainty: str
    note: str = ""

    @property
    def name(self) -> str:
        """The node's name in feature tables and models: ``n<number>`` (features ``n1.p``, ``n1.dev``)."""
        return f"n{self.number}"


_COL = "column order of column_names.txt"
NODES: dict[int, OpportunityNode] = {n.number: n for n in (
    OpportunityNode(1, "acc_rkn_up.acc", "right thigh (above the knee)", "stated",
                    "the text's thigh node (p-feature along the femur); RKN^ is the one thigh accelerometer"),
    OpportunityNode(2, "acc_hip.acc", "hip", "rule",
                    "a vertical-segment node (both features); 2 = HIP and 6 = BACK by " + _COL),
    OpportunityNode(3, "acc_lua_up.acc", "left upper arm (upper)", "reconstructed", _COL),
    OpportunityNode(4, "acc_rua_low.acc", "right upper arm (lower)", "reconstructed", _COL),
    OpportunityNode(5, "acc_lh.acc", "left hand", "reconstructed", _COL),
    OpportunityNode(6, "acc_back.acc", "back", "rule",
                    "a vertical-segment node (both features); 2 = HIP and 6 = BACK by " + _COL),
    OpportunityNode(7, "acc_rkn_low.acc", "right shank (below the knee)", "stated",
                    "the text's tibia node; RKN_ is the one shank accelerometer"),
    OpportunityNode(8, "acc_rwr.acc", "right wrist", "reconstructed", _COL),
    OpportunityNode(9, "acc_rua_up.acc", "right upper arm (upper)", "reconstructed", _COL),
    OpportunityNode(10, "acc_lua_low.acc", "left upper arm (lower)", "reconstructed", _COL),
    OpportunityNode(11, "acc_lwr.acc", "left wrist", "reconstructed", _COL),
    OpportunityNode(12, "acc_rh.acc", "right hand", "reconstructed", _COL),
    OpportunityNode(13, "imu_back.acc", "back (IMU)", "stated",
                    "the text's 'second node for the back', one of the gyroscope/magnetometer nodes 13-21"),
    OpportunityNode(14, "imu_rua.acc", "right upper arm (IMU)", "reconstructed", _COL),
    OpportunityNode(15, "imu_rla.acc", "right lower arm (IMU)", "reconstructed", _COL),
    OpportunityNode(16, "imu_lua.acc", "left upper arm (IMU)", "reconstructed", _COL),
    OpportunityNode(17, "imu_lla.acc", "left lower arm (IMU)", "reconstructed", _COL),
    OpportunityNode(18, "imu_l-shoe.acc_nav", "left foot (shoe IMU, navigation frame)", "reconstructed",
                    "each shoe counted twice (navigation and body frame) to reach 21 nodes"),
    OpportunityNode(19, "imu_l-shoe.acc", "left foot (shoe IMU, body frame)", "stated",
                    "the text's feet nodes are 19 and 21; left = 19 and the body frame are reconstructed"),
    OpportunityNode(20, "imu_r-shoe.acc_nav", "right foot (shoe IMU, navigation frame)", "reconstructed",
                    "each shoe counted twice (navigation and body frame) to reach 21 nodes"),
    OpportunityNode(21, "imu_r-shoe.acc", "right foot (shoe IMU, body frame)", "stated",
                    "the text's feet nodes are 19 and 21; right = 21 and the body frame are reconstructed"),
)}
"""Fig. 3.1's 21 nodes, by number."""

THESIS_NODES = (1, 2, 6, 7, 13, 19, 21)
"""The 7 nodes of configurations 1-31 (configuration 1's feature set)."""
_VERTICAL = (1, 2, 6, 7)
"""Nodes with both features (p and dev); the others of :data:`THESIS_NODES` get the dev-feature only."""


def node_kinds(number: int) -> tuple[str, ...]:
    """The thesis's features of a node: ``("p", "dev")`` for 1, 2, 6, 7, ``("dev",)`` otherwise (ch. 3.3.1)."""
    if number not in NODES:
        raise ValidationError(f"OPPORTUNITY node numbers are 1-21 (fig. 3.1), got {number}")
    return ("p", "dev") if number in _VERTICAL else ("dev",)


@dataclass(frozen=True)
class Configuration(ResultMixin):
    """One configuration of fig. 3.7.

    Attributes
    ----------
    number
        1-38.
    nodes
        Node numbers (fig. 3.1).
    certainty
        ``"stated"`` (the nodes are given in the text), ``"constrained"`` (the text states a property it must have,
        the nodes are reconstructed) or ``"reconstructed"``.
    extra
        Baselines only (32-38): additional window means, ``{node: ["gyr", "mag"]}``.
    note
        What the text says about it, or how it was built.
    """

    number: int
    nodes: tuple[int, ...]
    certainty: str
    extra: dict[str, list[str]] = field(default_factory=dict)
    note: str = ""

    @property
    def threshold_features(self) -> list[str]:
        """The threshold classifier's features in the thesis's notation (``["1p", "1d", ...]``); 1-31 only."""
        if self.number > 31:
            return []
        return [f"{n}{'p' if k == 'p' else 'd'}" for n in self.nodes for k in node_kinds(n)]

    @property
    def node_names(self) -> list[str]:
        """The nodes' names (``n1``, ...)."""
        return [NODES[n].name for n in self.nodes]


def threshold_configurations() -> dict[int, Configuration]:
    """Configurations 1-31 by the reconstructed rule, every stated fact kept.

    Of the 7 nodes, the thigh (1) and the feet (19, 21) are what the text singles out, the others
    ``O = {2, 6, 7, 13}`` are the trunk and shank. The 31 node sets are:

    - (A, 15) the thigh, both feet and at least one of ``O``; it holds configuration 1 (all 7) and 22
      (``{1, 2, 13, 19, 21}``);
    - (B, 5) both feet and at least 3 of ``O``, without the thigh: numbers 15, 16, 17, 18, 21 (the stated 'hole');
    - (C, 10) the thigh, one foot and at least 3 of ``O``;
    - (D, 1) the thigh and all of ``O``, no foot: number 31 (stated: neither foot).

    Numbers 1, 22, 15-18, 21 and 31 are pinned as stated; the rest take A then C in order (largest first, then
    by node numbers). Only the node sets of 1 and 22 are stated; the others are ``"constrained"`` (15-18, 21,
    31) or ``"reconstructed"``.
    """
    others = (2, 6, 7, 13)

    def key(s: tuple[int, ...]) -> tuple[int, tuple[int, ...]]:
        return (-len(s), s)

    subsets = sorted((c for k in range(5) for c in itertools.combinations(others, k)), key=key)
    group_a = [tuple(sorted({1, 19, 21, *s})) for s in subsets if s]
    group_b = [tuple(sorted({19, 21, *s})) for s in subsets if len(s) >= 3]
    group_c = [tuple(sorted({1, f, *s})) for f in (19, 21) for s in subsets if len(s) >= 3]
    c1, c22, c31 = (1, 2, 6, 7, 13, 19, 21), (1, 2, 13, 19, 21), (1, 2, 6, 7, 13)
    pinned: dict[int, tuple[tuple[int, ...], str, str]] = {
        1: (c1, "stated", "configuration 1's feature set {1p, 2p, 6p, 7p, 1d, 2d, 6d, 7d, 13d, 19d, 21d}"),
        22: (c22, "stated", "the thesis's best: nodes {1, 2, 13, 19, 21}, 7 features"),
        31: (c31, "constrained", "stated: neither foot (19, 21); nodes reconstructed"),
    }
    for num, nodes in zip((15, 16, 17, 18, 21), group_b, strict=True):
        pinned[num] = (nodes, "constrained", "stated: without node 1 (the thigh); nodes reconstructed")
    rest = [s for s in group_a if s not in (c1, c22)] + group_c
    free = [k for k in range(1, 32) if k not in pinned]
    out = {k: Configuration(k, *pinned[k]) for k in pinned}
    for k, nodes in zip(free, rest, strict=True):
        out[k] = Configuration(k, nodes, "reconstructed", note="built by the rule")
    return dict(sorted(out.items()))


def _baseline_configurations() -> dict[int, Configuration]:
    every = tuple(range(1, 22))
    imus = {str(n): ["gyr", "mag"] for n in range(13, 22)}
    return {
        32: Configuration(32, tuple(range(1, 13)), "reconstructed",
                          note="more than 7 nodes, accelerometer means: the 12 accelerometer nodes (reconstructed)"),
        33: Configuration(33, every, "reconstructed",
                          note="more than 7 nodes, accelerometer means: all 21 nodes (reconstructed)"),
        34: Configuration(34, every, "stated", imus,
                          note="21 nodes, gyroscope and magnetometer means at nodes 13-21; F = 113 in the text"),
        35: Configuration(35, every, "constrained", {"13": ["gyr", "mag"]},
                          note="stated: gyroscope and magnetometer at node 13; nodes reconstructed (all 21)"),
        36: Configuration(36, every, "constrained", {"13": ["gyr"]},
                          note="stated: gyroscope at node 13; nodes reconstructed (all 21)"),
        37: Configuration(37, every, "constrained", {"13": ["mag"]},
                          note="stated: magnetometer at node 13; nodes reconstructed (all 21)"),
        38: Configuration(38, tuple(range(1, 14)), "constrained", {"13": ["mag"]},
                          note="stated: magnetometer at node 13 (as 37); nodes reconstructed (the 12 accelerometer "
                               "nodes and 13: fig. 3.7 shows how 37 and 38 differ, the text does not)"),
    }


CONFIGURATIONS: dict[int, Configuration] = {**threshold_configurations(), **_baseline_configurations()}
"""Fig. 3.7's 38 configurations, by number (1-31 both algorithms' families, 32-38 the baselines only)."""


def configuration(number: int) -> Configuration:
    """Configuration ``number`` (1-38)."""
    if number not in CONFIGURATIONS:
        raise ValidationError(f"OPPORTUNITY configurations are numbered 1-38 (fig. 3.7), got {number}")
    return CONFIGURATIONS[number]
