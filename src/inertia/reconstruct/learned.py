"""A learned peer of the nearest-neighbour reconstruction (issue 21, item 3): a small neural network mapping the five
sensors' features of a frame to every body segment's orientation, as today's sparse-IMU estimators (TransPose,
PIP, DynaIP) do, trained on the same :class:`~inertia.reconstruct.database.ShapeDatabase` and features.

Inputs (:func:`peer_inputs`, one row per frame, SI): the features the nearest-neighbour method compares (thesis
eqs. 5.16-5.20), made continuous and heading-free:

- **RO** (eq. 5.16): each non-reference sensor's orientation relative to the pelvis, ``q~⁻¹ ⊗ q^j``, as the first
  two columns of its rotation matrix (the 6D representation of Zhou et al. 2019, continuous where quaternions
  have a sign and Euler angles a seam), 6 numbers per sensor;
- the pelvis's **tilt**: the world's up axis in the pelvis frame, ``R(q~)ᵀ e_z`` (3 numbers). The heights of
  eq. 5.20 are measured in the world, so they depend on how the pelvis leans; the method of ch. 5.5.3 uses ``q~``
  for the same reason (eq. 5.26). The heading is left out: the shape does not depend on it;
- **RR** (eq. 5.18): the ``C(B, 2)`` ranges, m; **RH** (eq. 5.20): the ``B - 1`` heights above the pelvis, m.

Outputs: the shape (eq. 5.11), i.e. every body segment's orientation relative to the pelvis, regressed in the 6D
representation and turned into a rotation by Gram-Schmidt (Zhou et al. 2019, their eq. (the "6D" mapping)); the
loss is the squared Frobenius distance of the rotation matrices, which is continuous and does not see the sign of a
quaternion. The pose is then composed as the method's eq. 5.32 does: rotated by the measured pelvis orientation,
the sensor segments replaced by their measured orientations, segments above the pelvis (Bandai's ``joint_Root``)
set to the world frame; positions for e^P by forward kinematics on each row's own skeleton
(:func:`inertia.reconstruct.evaluate.score_frames`).

PyTorch (the ``learned`` extra, CPU) is imported inside the functions that need it, so the package imports without
it. :class:`PeerNetwork` is a scikit-learn estimator on ``(n, D)`` rows with quaternion targets ``(n, J, 4)``;
:class:`PeerReconstructor` adds the database layout and reads and writes one file.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator

from inertia.core import rotations as rot
from inertia.core.atomic import atomic_write, check_writable
from inertia.core.errors import FileFormatError, ValidationError
from inertia.reconstruct import metrics as mt
from inertia.reconstruct._files import check_header
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import Features, check_features, check_sensors

__all__ = ["MODEL_FORMAT", "PeerNetwork", "PeerReconstructor", "have_torch", "input_names", "peer_inputs",
           "six_d_to_matrix", "train_peer"]

MODEL_FORMAT = "inertia.reconstruct.PeerModel"
MODEL_VERSION = 1


def have_torch() -> bool:
    """Whether PyTorch can be imported (the ``learned`` extra)."""
    try:
        import torch  # noqa: F401
    except ImportError:
        return False
    return True


def _torch() -> Any:
    try:
        import torch
    except ImportError:
        raise ValidationError("the learned peer needs PyTorch: pip install 'inertia[learned]' (CPU wheel, "
                              "Python 3.11)") from None
    return torch


@contextmanager
def _threads(n: int) -> Any:
    """Torch intra-op threads bounded to ``n`` for the block (torch's setting is process-wide: restored after)."""
    torch = _torch()
    before = torch.get_num_threads()
    torch.set_num_threads(max(1, int(n)))
    try:
        yield torch
    finally:
        torch.set_num_threads(before)


def input_names(sensors: Sequence[str] | str | None = None,
                features: Sequence[str] | str | None = None) -> list[str]:
    """Names of the :func:`peer_inputs` columns, in order."""
    sub = check_sensors(sensors)
    feats = check_features(features)
    out = []
    if "ro" in feats:
        out += [f"{s}.ro6d[{i}]" for s in sub[1:] for i in range(6)]
    out += [f"{sub[0]}.up[{a}]" for a in "xyz"]
    if "rr" in feats:
        from inertia.reconstruct.features import sensor_pairs

        out += [f"{a}-{b}.range_m" for a, b in sensor_pairs(sub)]
    if "rh" in feats:
        out += [f"{s}.height_m" for s in sub[1:]]
    return out


def peer_inputs(features: Features, feature_types: Sequence[str] | str | None = None) -> NDArray[np.float64]:
    """The network's input rows ``(n, D)`` from measured features (module docstring): RO in 6D (relative to the
    pelvis, eq. 5.16), the pelvis tilt, RR (m), RH (m), for the types in ``feature_types`` (default all three;
    the tilt is always in, as the pelvis orientation always is for the method)."""
    feats = check_features(feature_types)
    n = features.n_frames
    cols = []
    if "ro" in feats:
        m = rot.to_matrix(features.relative_orientations())  # (n, B-1, 3, 3)
        cols.append(m[..., :, :2].transpose(0, 1, 3, 2).reshape(n, -1))
    cols.append(rot.to_matrix(features.reference)[:, 2, :])  # R^T e_z: the third row of R
    for name, v in (("rr", features.ranges), ("rh", features.heights)):
        if name in feats:
            if v is None:
                raise ValidationError(f"the features have no {'ranges' if name == 'rr' else 'heights'}: measure "
                                      f"them or leave {name!r} out of the peer's features")
            cols.append(v)
    return np.concatenate(cols, axis=1)


def six_d_to_matrix(x: Any) -> Any:
    """Zhou et al. 2019's 6D -> rotation: ``(..., 6)`` (two 3-vectors) to ``(..., 3, 3)`` with columns
    ``b1 = a1/|a1|``, ``b2`` = ``a2`` minus its ``b1`` part, normalised, ``b3 = b1 × b2``. Works on numpy arrays and
    torch tensors."""
    torch = None if isinstance(x, np.ndarray) else _torch()
    lib = np if torch is None else torch
    a1, a2 = x[..., 0:3], x[..., 3:6]

    def unit(v: Any) -> Any:
        n = lib.sqrt((v * v).sum(-1, keepdims=True)) if torch is None else v.norm(dim=-1, keepdim=True)
        return v / (n + 1e-8)

    b1 = unit(a1)
    b2 = unit(a2 - (b1 * a2).sum(-1, keepdims=True) * b1) if torch is None else \
        unit(a2 - (b1 * a2).sum(-1, keepdim=True) * b1)
    b3 = np.cross(b1, b2) if torch is None else torch.linalg.cross(b1, b2, dim=-1)
    return lib.stack([b1, b2, b3], -1)


def _mlp(torch: Any, n_in: int, n_out: int, width: int, depth: int) -> Any:
    layers: list[Any] = []
    d = n_in
    for _ in range(depth):
        layers += [torch.nn.Linear(d, width), torch.nn.SiLU()]
        d = width
    layers.append(torch.nn.Linear(d, n_out))
    return torch.nn.Sequential(*layers)


def _check_int(name: str, v: Any, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
        raise ValidationError(f"{name} must be an integer >= {low}, got {v!r}")
    return int(v)


def _check_float(name: str, v: Any, low: float, high: float, *, open_low: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.floating) or not np.isfinite(v) or v > high or (
            v <= low if open_low else v < low):
        raise ValidationError(f"{name} must be a number in {'(' if open_low else '['}{low}, {high}], got {v!r}")
    return float(v)


class PeerNetwork(BaseEstimator):
    """An MLP from feature rows to segment orientations (module docstring), trained with Adam and early stopping.

    Parameters
    ----------
    width : hidden units per layer.
    depth : hidden layers.
    max_epochs : upper bound on passes over the training rows.
    patience : epochs without a better validation loss before stopping (the best epoch's weights are kept).
    learning_rate : Adam's step size.
    batch_size : rows per gradient step.
    weight_decay : Adam's L2 penalty.
    validation_fraction : share of the training *groups* (recordings: frames of one take are near duplicates, so
        a split by rows would validate on the training data) held out for early stopping, in ``(0, 0.5]``.
    seed : seeds the weights (``torch.manual_seed`` inside a forked RNG: the global state is left alone), the
        validation split and the shuffling (``numpy.random.default_rng``).
    n_threads : torch threads during fit and predict (default ``min(2, cpu count)``; the setting is restored).

    Attributes
    ----------
    n_features_in_ : input width D.
    n_segments_ : J, the segments predicted.
    x_mean_, x_scale_ : ``(D,)`` the input normalisation (training rows' mean and standard deviation).
    history_ : per epoch ``{"epoch", "train_loss", "val_loss", "val_angle_deg"}``.
    best_epoch_ : the epoch whose weights are kept; ``n_epochs_`` the epochs run.
    train_s_ : training wall time, s. ``n_train_``, ``n_val_``: rows.
    module_ : the torch module (weights of the best epoch).
    """

    def __init__(self, width: int = 256, depth: int = 3, max_epochs: int = 20, patience: int = 4,
                 learning_rate: float = 1e-3, batch_size: int = 512, weight_decay: float = 0.0,
                 validation_fraction: float = 0.1, seed: int = 0, n_threads: int | None = None) -> None:
        self.width = width
        self.depth = depth
        self.max_epochs = max_epochs
        self.patience = patience
        self.learning_rate = learning_rate
        self.batch_size = batch_size
        self.weight_decay = weight_decay
        self.validation_fraction = validation_fraction
        self.seed = seed
        self.n_threads = n_threads

    def _check_params(self) -> None:
        _check_int("width", self.width, 1)
        _check_int("depth", self.depth, 1)
        _check_int("max_epochs", self.max_epochs, 1)
        _check_int("patience", self.patience, 1)
        _check_int("batch_size", self.batch_size, 1)
        _check_int("seed", self.seed, 0)
        _check_float("learning_rate", self.learning_rate, 0.0, 1.0, open_low=True)
        _check_float("weight_decay", self.weight_decay, 0.0, 1.0)
        _check_float("validation_fraction", self.validation_fraction, 0.0, 0.5, open_low=True)
        if self.n_threads is not None:
            _check_int("n_threads", self.n_threads, 1)

    def _n_threads(self) -> int:
        return self.n_threads if self.n_threads is not None else min(2, os.cpu_count() or 1)

    def fit(self, X: Any, y: Any, groups: Any = None) -> PeerNetwork:
        """Train on rows ``X`` ``(n, D)`` and unit-quaternion targets ``y`` ``(n, J, 4)`` (sign free).

        ``groups`` ``(n,)``: the recording of each row; the validation split holds out whole groups (default:
        every row its own group)."""
        self._check_params()
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] < 2:
            raise ValidationError(f"X must be (n, D) feature rows with n >= 2, got shape {X.shape}")
        if y.ndim != 3 or y.shape[0] != X.shape[0] or y.shape[2] != 4:
            raise ValidationError(f"y must be (n, J, 4) quaternions for the {X.shape[0]} rows of X, got {y.shape}")
        if not (np.isfinite(X).all() and np.isfinite(y).all()):
            raise ValidationError("X and y must be finite: drop the frames with missing features first")
        g = np.arange(X.shape[0]) if groups is None else np.asarray(groups)
        if g.shape != (X.shape[0],):
            raise ValidationError(f"groups must have one entry per row ({X.shape[0]}), got shape {g.shape}")
        rng = np.random.default_rng(self.seed)
        uniq = np.unique(g)
        if len(uniq) < 2:
            raise ValidationError("the validation split needs at least two groups (recordings)")
        n_val = max(1, round(self.validation_fraction * len(uniq)))
        val_groups = rng.choice(uniq, size=min(n_val, len(uniq) - 1), replace=False)
        is_val = np.isin(g, val_groups)
        self.x_mean_ = X[~is_val].mean(axis=0)
        scale = X[~is_val].std(axis=0)
        self.x_scale_ = np.where(scale > 1e-9, scale, 1.0)
        self.n_features_in_ = X.shape[1]
        self.n_segments_ = y.shape[1]
        target = rot.to_matrix(rot.normalize(y))
        t0 = time.perf_counter()
        with _threads(self._n_threads()) as torch, torch.random.fork_rng(devices=[]):
            torch.manual_seed(self.seed)
            module = _mlp(torch, self.n_features_in_, 6 * self.n_segments_, self.width, self.depth)
            xs = torch.as_tensor((X - self.x_mean_) / self.x_scale_, dtype=torch.float32)
            ys = torch.as_tensor(target, dtype=torch.float32)
            tr = np.flatnonzero(~is_val)
            va = torch.as_tensor(np.flatnonzero(is_val))
            opt = torch.optim.Adam(module.parameters(), lr=self.learning_rate, weight_decay=self.weight_decay)
            best, best_state, since = np.inf, None, 0
            self.history_: list[dict[str, float]] = []
            for epoch in range(1, self.max_epochs + 1):
                module.train()
                order = torch.as_tensor(rng.permutation(tr))
                total = 0.0
                for a in range(0, len(order), self.batch_size):
                    idx = order[a:a + self.batch_size]
                    loss = self._loss(module(xs[idx]), ys[idx])
                    opt.zero_grad()
                    loss.backward()
                    opt.step()
                    total += float(loss.detach()) * len(idx)
                module.eval()
                with torch.no_grad():
                    r_hat = six_d_to_matrix(module(xs[va]).reshape(-1, self.n_segments_, 6))
                    val = float(((r_hat - ys[va]) ** 2).sum((-2, -1)).mean())
                    cos = ((r_hat * ys[va]).sum((-2, -1)) - 1.0) / 2.0
                    ang = float(torch.arccos(cos.clamp(-1.0, 1.0)).mean()) * 180.0 / np.pi
                self.history_.append({"epoch": float(epoch), "train_loss": total / len(tr), "val_loss": val,
                                      "val_angle_deg": ang})
                if val < best - 1e-6:
                    best, since = val, 0
                    best_state = {k: v.detach().clone() for k, v in module.state_dict().items()}
                    self.best_epoch_ = epoch
                else:
                    since += 1
                    if since >= self.patience:
                        break
            module.load_state_dict(best_state)
            module.eval()
        self.module_ = module
        self.n_epochs_ = len(self.history_)
        self.n_train_, self.n_val_ = len(tr), int(is_val.sum())
        self.train_s_ = time.perf_counter() - t0
        return self

    def _loss(self, out: Any, target: Any) -> Any:
        r_hat = six_d_to_matrix(out.reshape(out.shape[0], self.n_segments_, 6))
        return ((r_hat - target) ** 2).sum((-2, -1)).mean()

    def _check_X(self, X: Any) -> NDArray[np.float64]:
        if not hasattr(self, "module_"):
            raise ValidationError("this PeerNetwork is not fitted yet: call fit (or PeerReconstructor.load) first")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValidationError(f"X must have shape (n, {self.n_features_in_}) (the width it was trained on: "
                                  f"same sensors and feature types), got {X.shape}")
        if not np.isfinite(X).all():
            raise ValidationError("X has missing (NaN) or infinite values: cut or fill those frames first")
        return X

    def predict_matrix(self, X: Any) -> NDArray[np.float64]:
        """Rotation matrices ``(n, J, 3, 3)`` of the predicted segments."""
        X = self._check_X(X)
        with _threads(self._n_threads()) as torch, torch.no_grad():
            out = self.module_(torch.as_tensor((X - self.x_mean_) / self.x_scale_, dtype=torch.float32))
            return six_d_to_matrix(out.reshape(-1, self.n_segments_, 6)).double().numpy()

    def predict(self, X: Any) -> NDArray[np.float64]:
        """Unit quaternions ``(n, J, 4)`` ``[w, x, y, z]`` (w >= 0) of the predicted segments."""
        m = self.predict_matrix(X)
        return rot.from_matrix(m) if len(m) else np.zeros((0, self.n_segments_, 4))

    # --- the parts save/load need ---
    def _state(self) -> dict[str, Any]:
        torch = _torch()
        return {"params": json.dumps(self.get_params()),
                "fitted": json.dumps({"n_features_in_": self.n_features_in_, "n_segments_": self.n_segments_,
                                      "best_epoch_": self.best_epoch_, "n_epochs_": self.n_epochs_,
                                      "train_s_": self.train_s_, "n_train_": self.n_train_, "n_val_": self.n_val_,
                                      "history_": self.history_}),
                "x_mean": torch.as_tensor(self.x_mean_), "x_scale": torch.as_tensor(self.x_scale_),
                "state_dict": {k: v.detach().clone() for k, v in self.module_.state_dict().items()}}

    @classmethod
    def _from_state(cls, state: dict[str, Any]) -> PeerNetwork:
        torch = _torch()
        net = cls(**json.loads(state["params"]))
        for k, v in json.loads(state["fitted"]).items():
            setattr(net, k, v)
        net.x_mean_ = state["x_mean"].double().numpy()
        net.x_scale_ = state["x_scale"].double().numpy()
        module = _mlp(torch, net.n_features_in_, 6 * net.n_segments_, net.width, net.depth)
        module.load_state_dict(state["state_dict"])
        module.eval()
        net.module_ = module
        return net


@dataclass(frozen=True)
class _Layout:
    """Where the predicted segments go in a pose of the database's skeleton."""

    n_segments: int
    reference: int
    predicted: tuple[int, ...]   # skeleton indices of the J predicted segments (body segments but the pelvis)
    columns: tuple[int, ...]     # their columns in ShapeDatabase.shapes
    above: tuple[int, ...]       # segments above the pelvis (set to the world frame)
    sensor_segments: tuple[int, ...]

    @classmethod
    def of(cls, db: ShapeDatabase, sensors: Sequence[str]) -> _Layout:
        ref = db.reference
        body = [int(s) for s in mt.body_segments(db.skeleton, ref) if s != ref]
        others = db.others.tolist()
        above = [i for i in range(db.skeleton.n_segments) if i not in body and i != ref]
        return cls(db.skeleton.n_segments, ref, tuple(body), tuple(others.index(s) for s in body), tuple(above),
                   tuple(db.sensor_segment(s) for s in sensors))


class PeerReconstructor:
    """Full-body poses from a trained :class:`PeerNetwork` (made by :func:`train_peer` or :meth:`load`).

    Attributes
    ----------
    network : the fitted network.
    sensors, features : the sensors and feature types its inputs hold.
    layout : the database skeleton's segment layout the outputs fill.
    info : what it was trained on (rows, inputs), for result files.
    """

    def __init__(self, network: PeerNetwork, sensors: Sequence[str], features: Sequence[str], layout: _Layout,
                 info: dict[str, Any] | None = None) -> None:
        self.network = network
        self.sensors = check_sensors(sensors)
        self.features = check_features(features)
        self.layout = layout
        self.info = dict(info or {})

    def reconstruct(self, features: Features) -> NDArray[np.float64]:
        """Segment-to-world orientations ``(n, S, 4)`` for every frame of ``features`` (eq. 5.32's composition)."""
        f = features if features.sensors == self.sensors else features.subset(self.sensors)
        shape = self.network.predict(peer_inputs(f, self.features))
        lay = self.layout
        q_ref = f.reference
        out = np.empty((f.n_frames, lay.n_segments, 4))
        out[:, lay.reference] = q_ref
        out[:, list(lay.predicted)] = rot.apply_reference(q_ref[:, None, :], shape)
        if lay.above:
            out[:, list(lay.above)] = rot.identity((f.n_frames, len(lay.above)))
        out[:, list(lay.sensor_segments)] = f.orientations
        return out

    def save(self, path: str | PathLike[str]) -> Path:
        """One file (``torch.save`` of a dict of tensors and JSON strings: readable with ``weights_only=True``):
        the weights' ``state_dict``, the hyperparameters, the input normalisation, the layout. Written
        atomically."""
        torch = _torch()
        path = check_writable(path, what="peer model")
        blob = {"format": MODEL_FORMAT, "version": MODEL_VERSION, **self.network._state(),
                "header": json.dumps({"sensors": list(self.sensors), "features": list(self.features),
                                      "layout": self.layout.__dict__, "info": self.info})}
        with atomic_write(path, "wb") as fh:
            torch.save(blob, fh)
        return path

    @classmethod
    def load(cls, path: str | PathLike[str]) -> PeerReconstructor:
        """Read a file of :meth:`save` (``torch.load(..., weights_only=True)``: no code runs from the file);
        :class:`FileFormatError` naming the file and field when it is not one."""
        torch = _torch()
        p = Path(path)
        if not p.is_file():
            raise FileFormatError(p, "no such file", field="path")
        try:
            blob = torch.load(p, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises pickle, zip and runtime errors alike
            raise FileFormatError(p, f"not a torch file readable with weights_only=True ({type(exc).__name__})",
                                  field="file") from None
        check_header(p, blob, MODEL_FORMAT, MODEL_VERSION, "peer model")
        try:
            head = json.loads(blob["header"])
            lay = head["layout"]
            layout = _Layout(int(lay["n_segments"]), int(lay["reference"]),
                             *(tuple(int(i) for i in lay[k]) for k in ("predicted", "columns", "above",
                                                                        "sensor_segments")))
            net = PeerNetwork._from_state(blob)
        except (KeyError, TypeError, ValueError, RuntimeError) as exc:
            raise FileFormatError(p, f"bad peer model ({type(exc).__name__}: {exc})", field="header") from None
        return cls(net, head["sensors"], head["features"], layout, head.get("info"))


def train_peer(db: ShapeDatabase, rows: Any = None, *, features: Features | None = None,
               sensors: Sequence[str] | str | None = None, feature_types: Sequence[str] | str | None = None,
               network: PeerNetwork | None = None) -> PeerReconstructor:
    """Train a peer on database ``rows`` (default all).

    Parameters
    ----------
    db : the training shapes (targets: each row's shape, eq. 5.11).
    rows : the training rows.
    features : the inputs of those rows (default their ideal features, :meth:`ShapeDatabase.features`; pass
        realistic ones, e.g. rows of :func:`inertia.reconstruct.realistic.feature_table`, to train as a user
        would).
    sensors, feature_types : which sensors and feature types the inputs use (default all five, RO+RR+RH).
    network : the (unfitted) network and its hyperparameters (default :class:`PeerNetwork()`).
    """
    sub = check_sensors(sensors)
    types = check_features(feature_types)
    r = np.arange(db.n_rows) if rows is None else np.asarray(rows, dtype=np.int64)
    if r.size < 2:
        raise ValidationError("train_peer needs at least two training rows")
    f = db.features(r, sub) if features is None else features.subset(sub)
    if f.n_frames != r.size:
        raise ValidationError(f"features have {f.n_frames} frames for {r.size} training rows")
    layout = _Layout.of(db, sub)
    net = PeerNetwork() if network is None else network
    net.fit(peer_inputs(f, types), db.shapes[r][:, list(layout.columns)], groups=db.recording[r])
    info = {"rows": int(r.size), "recordings": len(np.unique(db.recording[r])), "train_s": net.train_s_,
            "epochs": net.n_epochs_, "best_epoch": net.best_epoch_}
    return PeerReconstructor(net, sub, types, layout, info)
