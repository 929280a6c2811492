"""PointMass3D scenes: deterministic from their index, 20 + 20 obstacles inside the box."""
import hashlib
import subprocess
import sys

import numpy as np
import pytest

from lit_symplan.benchmark import (
    BOX_HALF_EXTENT_RANGE,
    CENTER_BOUND,
    SPHERE_RADIUS_RANGE,
    clutter_counts,
    make_scene,
    make_scenes,
)
from lit_symplan.geometry import SCENE_KEYS, compiled, sdf
from lit_symplan.geometry.testing import rotation_error

SCRIPT_HASH_SCENES = """
import hashlib, numpy as np
from lit_symplan.benchmark import make_scene
h = hashlib.sha256()
for e in range(0, 300, 7):
    s = make_scene(e)
    for k in ("sphere_centers", "sphere_radii", "box_centers", "box_half_extents", "box_rotations"):
        h.update(np.round(getattr(s, k), 12).tobytes())
print(h.hexdigest())
"""


def scenes_hash():
    h = hashlib.sha256()
    for e in range(0, 300, 7):
        s = make_scene(e)
        for k in SCENE_KEYS:
            h.update(np.round(getattr(s, k), 12).tobytes())
    return h.hexdigest()


def test_scene_is_a_function_of_its_index():
    a, b = make_scene(42), make_scene(42)
    for k in SCENE_KEYS:
        assert np.array_equal(getattr(a, k), getattr(b, k))
    assert not np.array_equal(make_scene(43).sphere_centers, a.sphere_centers)     # control
    assert not np.array_equal(make_scene(42, seed=1).sphere_centers, a.sphere_centers)
    # the first obstacles do not depend on how many follow (one stream per environment)
    assert np.array_equal(make_scene(42, n_spheres=20, n_boxes=0).sphere_centers, a.sphere_centers)


def test_scenes_identical_in_a_fresh_process():
    """Same bytes in a new interpreter (fresh hash seed, other thread count) as here."""
    env = {"PYTHONHASHSEED": "123", "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", SCRIPT_HASH_SCENES], capture_output=True, text=True,
                         env=env, check=True, timeout=120)
    assert out.stdout.strip() == scenes_hash()


@pytest.mark.parametrize("env", [0, 1, 137, 249, 250, 299])
def test_obstacles_inside_the_box(env):
    s = make_scene(env)
    assert s.n_spheres == 20 and s.n_boxes == 20
    for c in (s.sphere_centers, s.box_centers):
        assert np.all(np.abs(c) <= CENTER_BOUND) and CENTER_BOUND <= 1.0
    assert np.all((s.sphere_radii >= SPHERE_RADIUS_RANGE[0]) & (s.sphere_radii <= SPHERE_RADIUS_RANGE[1]))
    lo, hi = BOX_HALF_EXTENT_RANGE
    assert np.all((s.box_half_extents >= lo) & (s.box_half_extents <= hi))
    assert rotation_error(s.box_rotations) < 1e-12
    s.validate()
    # every obstacle touches [-1, 1]^3: its centre is inside, so sdf there is negative
    centres = np.concatenate([s.sphere_centers, s.box_centers])
    assert np.all(sdf(centres, s) < 0)


def test_free_volume_is_dense_clutter():
    """About 60-65 % of the box is free for the robot (sdf >= rho): real difficulty."""
    rng = np.random.default_rng(0)
    p = rng.uniform(-1, 1, (20000, 3))
    free = [np.mean(compiled.sdf_points(p, *compiled.scene_arrays(make_scene(e))) >= 0.03)
            for e in range(250, 260)]
    assert 0.55 < np.mean(free) < 0.70, np.mean(free)


def test_size_scale_and_counts():
    a, b = make_scene(9), make_scene(9, size_scale=0.5)
    assert np.allclose(b.sphere_radii, 0.5 * a.sphere_radii) and np.allclose(b.box_centers, a.box_centers)
    assert clutter_counts(40) == (20, 20) and clutter_counts(7) == (4, 3) and clutter_counts(0) == (0, 0)
    s = make_scene(3, *clutter_counts(11))
    assert (s.n_spheres, s.n_boxes) == (6, 5)
    batch = make_scenes([3, 4])
    assert batch.batch_shape == (2,) and np.array_equal(batch.box_centers[1], make_scene(4).box_centers)


@pytest.mark.parametrize("kwargs,message", [
    (dict(env_index=-1), "env_index must be >= 0"),
    (dict(env_index=0, n_spheres=-1), "obstacle counts"),
    (dict(env_index=0, size_scale=0), "size_scale must be positive"),
])
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_scene(**kwargs)
    with pytest.raises(ValueError, match="n_obstacles"):
        clutter_counts(-2)


def test_golden_values_env_250():
    """Golden numbers (generator pointmass3d-v1): the first held-out scene and its sdf at fixed
    points. If these move, every stored dataset and result was made on other obstacles."""
    s = make_scene(250)
    assert float(s.sphere_radii[0]) == pytest.approx(0.2682220434211807, abs=1e-15)
    assert s.box_centers[0].tolist() == pytest.approx(
        [-0.09729492433747045, 0.44548861365977055, -0.07474671022161794], abs=1e-15)
    p = np.array([[0, 0, 0], [0.5, -0.5, 0.25], [-0.9, 0.9, -0.9], [0.95, 0.95, 0.95], [0.1, 0.7, -0.3]],
                 float)
    gold = [0.11981788838343602, -0.09704136656186513, 0.04360843582148621, 0.5289720920964726,
            0.0721174250368927]
    assert sdf(p, s).tolist() == pytest.approx(gold, abs=1e-12)
    assert compiled.sdf_points(p, *compiled.scene_arrays(s)).tolist() == pytest.approx(gold, abs=1e-12)
