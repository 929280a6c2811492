"""The Franka Panda from its published URDF: kinematics in torch and a compiled twin.

The model is ``franka_panda/panda.urdf`` as the ``pybullet`` wheel ships it
(``pybullet_data.getDataPath()``), parsed by ``pytorch_kinematics`` (batched and
differentiable). Nothing here copies a link table: the compiled path reads every joint origin,
axis and parent from the parsed chain. Frame f of the chain (13 frames, in the chain's
breadth-first order, parents before children) sits at

    T_f(q) = T_parent(f)(q) @ S_f @ M_f(q_j),      S_f = link offset @ joint origin (4, 4),

with M_f the rotation about the joint's unit axis by q_j (Rodrigues) for a revolute joint,
the translation q_j * axis for a prismatic one, the identity for a fixed one. The seven arm
joints are the configuration q (7,); the two finger joints are held at ``FINGER_OPENING`` (a
value inside their limits), so the hand is one rigid body with link 7.

    urdf_path()                the URDF file; ImportError naming the ``arm`` extra without it
    panda()                    the parsed model (cached): chain, names, limits, frame arrays
    PandaModel.fk_torch(q)     q (..., 7) torch -> (..., F, 4, 4) world transforms (pytorch_kinematics)
    PandaModel.fk(q)           q (..., 7) numpy -> (..., F, 4, 4) (numba; tested equal to fk_torch)
    fk_frames(q, ...)          the numba kernel for one configuration, for the collision checks
"""
from __future__ import annotations

import contextlib
import functools
import io
import math
import os
from dataclasses import dataclass

import numba as nb
import numpy as np

_JIT = dict(cache=True, fastmath=False)

N_JOINTS = 7
FINGER_OPENING = 0.04      # m: both finger joints held fully open (their upper limit)
_ARM_HINT = "the arm needs the 'arm' extra: pip install -e '.[arm]' (pybullet, pytorch_kinematics)"


def urdf_path() -> str:
    """Path of ``franka_panda/panda.urdf`` inside the installed ``pybullet_data``."""
    try:
        import pybullet_data
    except ImportError as e:                                        # pragma: no cover
        raise ImportError(_ARM_HINT) from e
    path = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
    if not os.path.isfile(path):                                    # pragma: no cover
        raise FileNotFoundError(f"pybullet_data has no Panda URDF at {path}")
    return path


@dataclass(frozen=True)
class PandaModel:
    """The parsed Panda. Frame arrays (F = number of chain frames):

    frame_names (F,), parent (F,) int (-1: the root), static (F, 4, 4) = link offset @ joint
    origin, kind (F,) int (0 fixed, 1 revolute, 2 prismatic), qindex (F,) int (the arm joint
    0..6 that drives the frame; -1 for fixed frames and the held fingers), axis (F, 3) unit
    joint axes, held (F,) the value of a held (finger) joint. lower, upper (7,): joint limits.
    """

    chain: object
    joint_names: tuple
    lower: np.ndarray
    upper: np.ndarray
    frame_names: tuple
    parent: np.ndarray
    static: np.ndarray
    kind: np.ndarray
    qindex: np.ndarray
    axis: np.ndarray
    held: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.frame_names)

    def frame(self, name: str) -> int:
        """Index of the frame called ``name``; ValueError naming the known ones otherwise."""
        if name not in self.frame_names:
            raise ValueError(f"no frame {name!r} in the Panda; frames: {list(self.frame_names)}")
        return self.frame_names.index(name)

    def check(self, name: str, q, atol: float = 1e-9) -> np.ndarray:
        """q (..., 7) as float64; ValueError naming ``name`` if it is not finite or leaves the limits."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim == 0 or q.shape[-1] != N_JOINTS:
            raise ValueError(f"{name} must have shape (..., {N_JOINTS}), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"{name} contains NaN or inf")
        bad = (q < self.lower - atol) | (q > self.upper + atol)
        if np.any(bad):
            idx = tuple(np.argwhere(bad)[0])
            j = idx[-1]
            raise ValueError(f"{name}: joint {j + 1} = {float(q[idx]):.4g} is outside its limits "
                             f"[{self.lower[j]:.4g}, {self.upper[j]:.4g}]")
        return q

    def full_joints(self, q):
        """Arm joints (..., 7) torch -> the chain's joint vector (..., 9) with the fingers held."""
        import torch
        fingers = q.new_full((*q.shape[:-1], len(self.joint_names_all) - N_JOINTS), FINGER_OPENING)
        return torch.cat([q, fingers], -1)

    @property
    def joint_names_all(self) -> list:
        return self.chain.get_joint_parameter_names()

    def fk_torch(self, q):
        """q (..., 7) torch -> (..., F, 4, 4) frame-to-world transforms, by pytorch_kinematics."""
        import torch
        if not isinstance(q, torch.Tensor) or q.shape[-1] != N_JOINTS:
            raise ValueError(f"fk_torch takes a torch tensor (..., {N_JOINTS}), got {type(q).__name__} "
                             f"{tuple(getattr(q, 'shape', ()))}")
        lead = q.shape[:-1]
        chain = self.chain if q.dtype == self.chain.dtype else self.chain.to(dtype=q.dtype)
        T = chain.forward_kinematics_tensor(self.full_joints(q.reshape(-1, N_JOINTS)))   # (F, B, 4, 4)
        return T.transpose(0, 1).reshape(*lead, self.n_frames, 4, 4)

    def fk(self, q) -> np.ndarray:
        """q (..., 7) numpy -> (..., F, 4, 4) by the compiled kernel (float64)."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim == 0 or q.shape[-1] != N_JOINTS:
            raise ValueError(f"fk takes configurations (..., {N_JOINTS}), got shape {q.shape}")
        flat = np.ascontiguousarray(q.reshape(-1, N_JOINTS))
        return fk_batch(flat, *self.kernel_args).reshape(*q.shape[:-1], self.n_frames, 4, 4)

    @property
    def kernel_args(self) -> tuple:
        """(parent, static, kind, qindex, axis, held): the argument tail of ``fk_frames``."""
        return self.parent, self.static, self.kind, self.qindex, self.axis, self.held


@functools.cache
def panda() -> PandaModel:
    """The Panda parsed from ``urdf_path()`` (float64 chain; cached per process)."""
    try:
        import pytorch_kinematics as pk
        import torch
    except ImportError as e:                                        # pragma: no cover
        raise ImportError(_ARM_HINT) from e
    with open(urdf_path()) as f:
        text = f.read()
    with contextlib.redirect_stderr(io.StringIO()):     # the parser lists tags it skips (material, contact)
        chain = pk.build_chain_from_urdf(text).to(dtype=torch.float64)
    names = chain.get_joint_parameter_names()
    lo, hi = chain.get_joint_limits()
    F = len(chain.parents_indices)
    eye = np.eye(4)
    static = np.empty((F, 4, 4))
    parent = np.empty(F, np.int64)
    kind = np.asarray(chain.joint_type_indices, np.int64)
    jidx = np.asarray(chain.joint_indices, np.int64)
    axis = np.zeros((F, 3))
    held = np.zeros(F)
    for f in range(F):
        lo_f = eye if chain.link_offsets[f] is None else chain.link_offsets[f][0].numpy()
        jo_f = eye if chain.joint_offsets[f] is None else chain.joint_offsets[f][0].numpy()
        static[f] = lo_f @ jo_f
        path = chain.parents_indices[f].tolist()
        parent[f] = path[-2] if len(path) > 1 else -1
        if jidx[f] >= 0:
            axis[f] = chain.axes[jidx[f]].numpy()
            if jidx[f] >= N_JOINTS:
                held[f] = FINGER_OPENING
    assert np.all(parent < np.arange(F)), "chain frames must list parents first"
    qindex = np.where(jidx < N_JOINTS, jidx, -1)
    frames = tuple(chain.idx_to_frame[f] for f in range(F))
    return PandaModel(chain, tuple(names[:N_JOINTS]), np.array(lo[:N_JOINTS], np.float64),
                      np.array(hi[:N_JOINTS], np.float64), frames, parent, np.ascontiguousarray(static),
                      kind, qindex, np.ascontiguousarray(axis), held)


# ---------------------------------------------------------------------------- compiled kinematics
@nb.njit(**_JIT)
def _motion(kind, ax, ay, az, v, M):
    """M (4, 4) <- the joint's motion: rotation by v about the unit axis, or translation v * axis."""
    for i in range(4):
        for j in range(4):
            M[i, j] = 1.0 if i == j else 0.0
    if kind == 1:
        c, s = math.cos(v), math.sin(v)
        C = 1.0 - c
        M[0, 0] = c + ax * ax * C
        M[0, 1] = ax * ay * C - az * s
        M[0, 2] = ax * az * C + ay * s
        M[1, 0] = ay * ax * C + az * s
        M[1, 1] = c + ay * ay * C
        M[1, 2] = ay * az * C - ax * s
        M[2, 0] = az * ax * C - ay * s
        M[2, 1] = az * ay * C + ax * s
        M[2, 2] = c + az * az * C
    elif kind == 2:
        M[0, 3] = v * ax
        M[1, 3] = v * ay
        M[2, 3] = v * az


@nb.njit(**_JIT)
def fk_frames(q, parent, static, kind, qindex, axis, held, out):
    """out (F, 4, 4) <- every frame's world transform at the configuration q (7,)."""
    M = np.empty((4, 4))
    L = np.empty((4, 4))
    for f in range(parent.shape[0]):
        v = q[qindex[f]] if qindex[f] >= 0 else held[f]
        _motion(kind[f], axis[f, 0], axis[f, 1], axis[f, 2], v, M)
        for i in range(4):                      # L = S_f @ M_f
            for j in range(4):
                acc = 0.0
                for k in range(4):
                    acc += static[f, i, k] * M[k, j]
                L[i, j] = acc
        p = parent[f]
        if p < 0:
            out[f] = L
        else:
            for i in range(4):                  # T_f = T_parent @ L
                for j in range(4):
                    acc = 0.0
                    for k in range(4):
                        acc += out[p, i, k] * L[k, j]
                    out[f, i, j] = acc


@nb.njit(**_JIT)
def fk_batch(Q, parent, static, kind, qindex, axis, held):
    """Q (B, 7) -> (B, F, 4, 4)."""
    out = np.empty((Q.shape[0], parent.shape[0], 4, 4))
    for b in range(Q.shape[0]):
        fk_frames(Q[b], parent, static, kind, qindex, axis, held, out[b])
    return out
