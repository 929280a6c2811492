"""Helpers of the rigid tests: geodesic pose batches and the evaluation arguments they share."""
import numpy as np
import torch

CELLS = "configs/cells/rigid"
RIGID_EVAL = ["--envs", "250,251", "--pairs", "2", "--no-progress"]


def geodesic_pose_batches(n_batches: int = 1, B: int = 8):
    """Geodesic 'expert' pose batches (env 0) in the DataModule's batch format."""
    from lit_symplan.benchmark import make_scene
    from lit_symplan.benchmark.rigid_problems import rigid_training_pairs
    from lit_symplan.geometry import SE3Poses
    from lit_symplan.geometry.scene import Scene
    scene = make_scene(0)
    s, g = (torch.tensor(x, dtype=torch.float64) for x in rigid_training_pairs(0, B, scene=scene))
    batch = {"paths": SE3Poses().geodesic(s, g, 64).float(), "start": s.float(), "goal": g.float(),
             "scene": Scene.stack([scene] * B).to_torch(dtype=torch.float32),
             "env_index": torch.zeros(B, dtype=torch.long)}
    return torch.utils.data.DataLoader([batch] * n_batches, batch_size=None, collate_fn=lambda b: b)


def pose_geodesic(start, goal) -> np.ndarray:
    """``SE3Poses.geodesic`` of one pose pair (7,), (7,) -> (64, 7) float64 numpy."""
    from lit_symplan.geometry import SE3Poses
    ends = [torch.as_tensor(np.asarray(x, np.float64))[None] for x in (start, goal)]
    return SE3Poses().geodesic(*ends, 64)[0].numpy()
