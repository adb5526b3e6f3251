"""OPPORTUNITY: fig. 3.1's nodes, fig. 3.7's configurations and the protocol end to end on synthetic files.

The synthetic folder has the real layout: ``meta/column_names.txt`` with all 250 columns as the original writes
them (checked against the data home's copy when it is there), ``label_legend.txt``, and ``dataset/S<k>-<run>.dat``
whitespace matrices with irregular ~30 Hz MILLISEC stamps, milli g integers and lost (NaN) samples.
"""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from tests.conftest import dataset_dir
from typer.testing import CliRunner

from inertia.activity.opportunity_nodes import (
    CONFIGURATIONS,
    NODES,
    THESIS_NODES,
    configuration,
    node_kinds,
    threshold_configurations,
)
from inertia.core.errors import DatasetError, InertiaWarning, ValidationError
from inertia.io.opportunity import read_opportunity_column_names

G0, G_OPP = 9.80665, 9.8
BODY_ACC = ("RKN^", "HIP", "LUA^", "RUA_", "LH", "BACK", "RKN_", "RWR", "RUA^", "LUA_", "LWR", "RH")
XSENS = ("BACK", "RUA", "RLA", "LUA", "LLA")
OBJECTS = ("CUP", "SALAMI", "WATER", "CHEESE", "BREAD", "KNIFE1", "MILK", "SPOON", "SUGAR", "KNIFE2", "PLATE",
           "GLASS")
REEDS = ("DISHWASHER S1", "FRIDGE S3", "FRIDGE S2", "FRIDGE S1", "MIDDLEDRAWER S1", "MIDDLEDRAWER S2",
         "MIDDLEDRAWER S3", "LOWERDRAWER S3", "LOWERDRAWER S2", "UPPERDRAWER", "DISHWASHER S3", "LOWERDRAWER S1",
         "DISHWASHER S2")
FIXED = ("DOOR1", "LAZYCHAIR", "DOOR2", "DISHWASHER", "UPPERDRAWER", "LOWERDRAWER", "MIDDLEDRAWER", "FRIDGE")
TRACKS = ("Locomotion", "HL_Activity", "LL_Left_Arm", "LL_Left_Arm_Object", "LL_Right_Arm", "LL_Right_Arm_Object",
          "ML_Both_Arms")
MG = "value = round(original_value), unit = milli g"
MG98 = "value = round(original_value / 9.8 * 1000), unit = milli g"
K1000 = "value = round(original_value * 1000), unit = "


def data_columns() -> list[str]:
    """The 243 data columns of the original ``column_names.txt`` (after ``Column: N``), in order."""
    cols = ["MILLISEC"]
    cols += [f"Accelerometer {loc} acc{a}; {MG}" for loc in BODY_ACC for a in "XYZ"]
    for loc in XSENS:
        cols += [f"InertialMeasurementUnit {loc} acc{a}; {MG98}" for a in "XYZ"]
        cols += [f"InertialMeasurementUnit {loc} gyro{a}; {K1000}unknown" for a in "XYZ"]
        cols += [f"InertialMeasurementUnit {loc} magnetic{a}; {K1000}unknown" for a in "XYZ"]
        cols += [f"InertialMeasurementUnit {loc} Quaternion{k}; {K1000}none" for k in "1234"]
    for loc in ("L-SHOE", "R-SHOE"):
        imu = f"InertialMeasurementUnit {loc}"
        cols += [f"{imu} Eu{a}; value = round(original_value), unit = degrees" for a in "XYZ"]
        cols += [f"{imu} Nav_A{a}; {MG98}" for a in "xyz"] + [f"{imu} Body_A{a}; {MG98}" for a in "xyz"]
        cols += [f"{imu} AngVelBodyFrame{a}; {K1000}mm/s" for a in "XYZ"]
        cols += [f"{imu} AngVelNavFrame{a}; {K1000}mm/s" for a in "XYZ"]
        cols += [f"{imu} Compass; value = round(original_value), unit = degrees"]
    for obj in OBJECTS:
        cols += [f"Accelerometer {obj} accX; {MG}"] * 3
        cols += [f"Accelerometer {obj} gyro{a}; value = round(original_value), unit = unknown" for a in "XY"]
    cols += [f"REED SWITCH {r}; value = original_value, unit = logical (0/1)" for r in REEDS]
    cols += [f"Accelerometer {f} acc{a}; {MG}" for f in FIXED for a in "XYZ"]
    cols += [f"LOCATION TAG{k} {a}; value = round(original_value), unit = millimetres" for k in "1234" for a in "XYZ"]
    return cols


def column_names_text() -> str:
    cols = data_columns()
    lines = ["Data columns:", ""] + [f"Column: {i} {c}" for i, c in enumerate(cols, start=1)]
    lines += ["", "Label columns: ", ""] + [f"Column: {len(cols) + i} {t}" for i, t in enumerate(TRACKS, start=1)]
    return "\r\n".join(lines)


LEGEND = "Unique index   -   Track name   -   Label name\r\n\r\n" + "".join(
    f"{c}   -   Locomotion   -   {n}\r\n" for c, n in ((1, "Stand"), (2, "Walk"), (4, "Sit"), (5, "Lie")))

# gravity's reaction in the sensor frame per posture code: thigh (x along the femur), shank, trunk, feet
UP = {1: ((1, 0, 0), (1, 0, 0), (1, 0, 0), (0, 0, 1)),      # stand
      2: ((1, 0, 0), (1, 0, 0), (1, 0, 0), (0, 0, 1)),      # walk (plus movement)
      4: ((0, 0, 1), (1, 0, 0), (1, 0, 0), (0, 0, 1)),      # sit: thigh horizontal
      5: ((0, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 0))}      # lie
NODE_ROLE = {"RKN^": 0, "RKN_": 1, "HIP": 2, "BACK": 2}


def run_matrix(rng: np.random.Generator, order: tuple[int, ...], episode_s: float = 6.0) -> np.ndarray:
    """One run: episodes of the codes in ``order`` with 1 s of null between, ~30 Hz irregular stamps."""
    rate = 30.0
    codes: list[int] = []
    for c in order:
        codes += [0] * int(rate) + [c] * int(episode_s * rate)
    n = len(codes)
    code = np.array(codes)
    dt = np.round(1000 / rate + rng.integers(-3, 4, n))  # whole ms, jittered: irregular
    ms = 1000 + np.cumsum(dt)
    cols = data_columns()
    m = np.zeros((n, len(cols) + len(TRACKS)))
    m[:, 0] = ms
    t = ms / 1000
    walk = (code == 2)[:, None]
    gait = 3.0 * np.sin(2 * np.pi * 1.8 * t)[:, None] * np.array([1.0, 0.3, 0.4])
    prev = np.maximum.accumulate(np.where(code > 0, np.arange(n), 0))
    posture = np.where(code > 0, code, code[prev])
    posture[posture == 0] = 1

    def vec(role: int) -> np.ndarray:
        up = np.array([UP[int(p)][role] for p in posture], dtype=float)
        return G0 * up + walk * gait * (2.0 if role == 3 else 1.0) + 0.08 * rng.standard_normal((n, 3))

    j = 1
    for loc in BODY_ACC:  # milli g (standard gravity)
        m[:, j:j + 3] = np.round(vec(NODE_ROLE.get(loc, 2)) / G0 * 1000)
        j += 3
    for _ in XSENS:  # BACK first: the trunk posture
        m[:, j:j + 3] = np.round(vec(2) / G_OPP * 1000)
        m[:, j + 3:j + 13] = rng.integers(-500, 500, (n, 10))
        j += 13
    for _ in ("L-SHOE", "R-SHOE"):
        m[:, j:j + 3] = rng.integers(-180, 180, (n, 3))
        m[:, j + 3:j + 6] = np.round(vec(3) / G_OPP * 1000)  # navigation frame
        m[:, j + 6:j + 9] = np.round(vec(3) / G_OPP * 1000)  # body frame
        m[:, j + 9:j + 15] = rng.integers(-2000, 2000, (n, 6))
        m[:, j + 15] = rng.integers(0, 360, n)
        j += 16
    m[:, j:len(cols)] = rng.integers(-50, 50, (n, len(cols) - j))
    m[:, 194:194 + len(REEDS)] = rng.integers(0, 2, (n, len(REEDS)))  # column 195: the first reed switch
    m[:, len(cols)] = code
    lost = rng.choice(np.arange(5, n - 5), 6, replace=False)
    m[lost, 1:4] = np.nan  # lost wireless samples of the thigh
    return m


def dat_text(m: np.ndarray) -> str:
    buf = io.StringIO()
    np.savetxt(buf, m, fmt="%.0f", delimiter=" ")
    return buf.getvalue().replace("nan", "NaN").replace("-0 ", "0 ")


def make_opportunity(root: Path, subjects=(1, 2), runs=("Drill", "ADL1", "ADL2", "ADL3", "ADL4", "ADL5"),
                     seed: int = 3) -> Path:
    (root / "meta").mkdir(parents=True)
    (root / "meta" / "column_names.txt").write_bytes(column_names_text().encode("latin-1"))
    (root / "meta" / "label_legend.txt").write_bytes(LEGEND.encode("latin-1"))
    (root / "dataset").mkdir()
    rng = np.random.default_rng(seed)
    orders = [(1, 2, 4, 5), (2, 4, 1, 5), (4, 1, 5, 2)]
    for s in subjects:
        for k, r in enumerate(runs):
            (root / "dataset" / f"S{s}-{r}.dat").write_text(dat_text(run_matrix(rng, orders[k % 3])))
    return root


@pytest.fixture(scope="module")
def opp_dir(tmp_path_factory) -> Path:
    return make_opportunity(tmp_path_factory.mktemp("opportunity"))


# ---- nodes and configurations ------------------------------------------------------------------------------------

def test_nodes_follow_the_text():
    assert len(NODES) == 21 and sorted(NODES) == list(range(1, 22))
    assert NODES[1].channel == "acc_rkn_up.acc" and "thigh" in NODES[1].body_part
    assert NODES[7].channel == "acc_rkn_low.acc" and "shank" in NODES[7].body_part
    assert NODES[13].channel == "imu_back.acc"
    assert {NODES[19].channel, NODES[21].channel} == {"imu_l-shoe.acc", "imu_r-shoe.acc"}
    assert {NODES[2].channel, NODES[6].channel} == {"acc_hip.acc", "acc_back.acc"}
    assert [n for n in NODES if NODES[n].certainty == "stated"] == [1, 7, 13, 19, 21]
    assert all(node_kinds(n) == ("p", "dev") for n in (1, 2, 6, 7))
    assert all(node_kinds(n) == ("dev",) for n in (13, 19, 21))
    with pytest.raises(ValidationError, match="1-21"):
        node_kinds(22)


def test_node_channels_exist_in_the_column_layout(tmp_path):
    p = tmp_path / "column_names.txt"
    p.write_bytes(column_names_text().encode("latin-1"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        cols = read_opportunity_column_names(p)
    assert len(cols) == 250
    chans = cols.channels()
    for n in NODES.values():
        assert n.channel in chans and len(chans[n.channel]) == 3 and chans[n.channel][0].unit == "m/s^2", n


def test_configurations_keep_every_stated_fact():
    cfg = threshold_configurations()
    assert sorted(cfg) == list(range(1, 32)) and len(CONFIGURATIONS) == 38
    sets = [c.nodes for c in cfg.values()]
    assert len(set(sets)) == 31  # no configuration twice
    assert all(set(s) <= set(THESIS_NODES) for s in sets)
    assert sorted(cfg[1].threshold_features) == sorted(["1p", "2p", "6p", "7p", "1d", "2d", "6d", "7d", "13d",
                                                        "19d", "21d"])
    assert cfg[22].nodes == (1, 2, 13, 19, 21) and len(cfg[22].threshold_features) == 7
    assert sorted(cfg[22].threshold_features) == ["13d", "19d", "1d", "1p", "21d", "2d", "2p"]
    assert [k for k, c in cfg.items() if 1 not in c.nodes] == [15, 16, 17, 18, 21]
    assert [k for k, c in cfg.items() if 19 not in c.nodes and 21 not in c.nodes] == [31]
    assert all(len(c.nodes) > 7 for k, c in CONFIGURATIONS.items() if k > 31)
    assert CONFIGURATIONS[34].nodes == tuple(range(1, 22)) and set(CONFIGURATIONS[34].extra) == {
        str(n) for n in range(13, 22)}
    assert {cfg[k].certainty for k in (1, 22)} == {"stated"}
    with pytest.raises(ValidationError, match="1-38"):
        configuration(39)
    assert CONFIGURATIONS[22].node_names == ["n1", "n2", "n13", "n19", "n21"]


# ---- the protocol, end to end ------------------------------------------------------------------------------------

FAST = {"r_grid": (95, 100), "l1_grid_s": (0.0, 0.5), "l2_grid_s": (0.0, 1.0), "l3_grid_s": (0.0, 1.0)}


def test_load_resamples_to_30_hz_and_maps_locomotion(opp_dir):
    from inertia.activity.protocols.opportunity import load_opportunity

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        recs = load_opportunity(opp_dir, subjects=["S1"], runs=["ADL1"])
    (key, rec), = recs.items()
    assert key == (1, "ADL1") and rec.subject == "1-ADL1" and rec.rate_hz == 30.0
    assert set(rec.acc) == {f"n{n}" for n in THESIS_NODES}
    assert set(np.unique(rec.labels)) == {"", "stand", "walk", "sit", "lie"}
    thigh = rec.acc["n1"]
    assert np.isnan(thigh).any(axis=1).sum() >= 6  # lost samples stay NaN (and their neighbours)
    g = np.nanmedian(np.linalg.norm(thigh[rec.labels == "stand"], axis=1))
    assert g == pytest.approx(G0, rel=0.02)  # milli g -> m/s^2
    with pytest.raises(DatasetError, match="not in"):
        load_opportunity(opp_dir, subjects=[7])


def test_runs_protocol_scores_every_subject(opp_dir):
    from inertia.activity.protocols.opportunity import run_opportunity

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        res = run_opportunity("runs", opp_dir, threshold_params=FAST, algorithms=["threshold", "knn1"],
                              configurations=[1, 22, 31])
    assert res.protocol == "runs" and set(res.configurations) == {"1", "22", "31"}
    assert res.configurations["22"] == ["n1", "n2", "n13", "n19", "n21"]
    for algo in ("threshold", "knn1"):
        for c in res.configurations:
            assert set(res.scores[algo][c]) == {"1", "2"}
    # the synthetic postures are separable: the thesis's best configuration must classify them
    assert res.mean("threshold", "22") > 0.8, res.scores["threshold"]
    assert res.mean("threshold", "1") > 0.8
    assert set(res.nested["best"]) == {"1", "2"}
    assert "resampled" in res.notes[0]


def test_loso_protocol_joins_each_subjects_runs(opp_dir):
    from inertia.activity.protocols.opportunity import run_opportunity

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        res = run_opportunity("loso", opp_dir, threshold_params=FAST, algorithms=["threshold"], configurations=[22])
    assert res.protocol == "loso" and set(res.scores["threshold"]["22"]) == {"1", "2"}
    assert res.mean("threshold", "22") > 0.8, res.scores
    assert "leave one subject out" in res.notes[0]


def test_bad_requests(opp_dir, tmp_path):
    from inertia.activity.protocols.opportunity import run_opportunity

    with pytest.raises(ValidationError, match="1-31"):
        run_opportunity("runs", opp_dir, configurations=[34])
    with pytest.raises(ValidationError, match="runs"):
        run_opportunity("within", opp_dir, configurations=[22])
    empty = tmp_path / "empty"
    (empty / "meta").mkdir(parents=True)
    with pytest.raises(DatasetError, match=r"\.dat"):
        run_opportunity("runs", empty)
    partial = make_opportunity(tmp_path / "partial", subjects=(3,), runs=("ADL1", "ADL2"))
    with warnings.catch_warnings(), pytest.raises(DatasetError, match="test runs"):
        warnings.simplefilter("ignore", InertiaWarning)
        run_opportunity("runs", partial, configurations=[22], algorithms=["knn1"])


def test_cli_evaluate_opportunity(opp_dir, tmp_path):
    from inertia.cli.main import app

    out = tmp_path / "opp.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        r = CliRunner().invoke(app, ["activity", "evaluate", "--dataset", "opportunity", "--data-dir", str(opp_dir),
                                     "--subjects", "1", "--algorithms", "ncc", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "best configuration" in r.output
    data = json.loads(out.read_text())
    assert data["protocol"] == "runs" and len(data["configurations"]) == 31
    assert set(data["scores"]["ncc"]["22"]) == {"1"} and "resampled" in data["notes"][0]


@pytest.mark.realdata
def test_fixture_layout_matches_the_real_column_names(tmp_path):
    real = dataset_dir("opportunity") / "meta" / "column_names.txt"
    mine = tmp_path / "column_names.txt"
    mine.write_bytes(column_names_text().encode("latin-1"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        a, b = read_opportunity_column_names(real), read_opportunity_column_names(mine)
    assert a.names == b.names
    assert [(c.channel, c.component, c.unit, c.factor) for c in a] == [(c.channel, c.component, c.unit, c.factor)
                                                                       for c in b]


def test_docs_tables_match_the_code():
    text = (Path(__file__).resolve().parents[2] / "docs" / "activity.md").read_text()
    configs = text.split("### Fig. 3.7's configurations", 1)[1]
    rows = {}
    for line in configs.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].isdigit() and int(cells[0]) <= 31:
            rows[int(cells[0])] = (tuple(int(v) for v in cells[1].split(", ")), cells[2].split(", "))
    cfg = threshold_configurations()
    assert rows == {k: (c.nodes, c.threshold_features) for k, c in cfg.items()}
    nodes = text.split("### Fig. 3.1's nodes", 1)[1].split("###", 1)[0]
    found = {}
    for line in nodes.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0].isdigit():
            found[int(cells[0])] = (cells[1].strip("`"), cells[3])
    assert found == {n.number: (n.channel, n.certainty) for n in NODES.values()}


@pytest.mark.realdata
@pytest.mark.slow
def test_runs_protocol_on_real_files():
    root = dataset_dir("opportunity")
    if not any(root.rglob("S*-ADL*.dat")):
        pytest.skip(f"no OPPORTUNITY .dat files under {root}: the data home holds only the metadata")
    from inertia.activity.protocols.opportunity import run_opportunity

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        res = run_opportunity("runs", root, configurations=[22], algorithms=["threshold"])
    # the thesis reports F1w about 0.85 for configuration 22 (mean over 4 subjects)
    assert res.mean("threshold", "22") > 0.6, res.scores
