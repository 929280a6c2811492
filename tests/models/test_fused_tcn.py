"""The fused forward (``models.fused_tcn``) computes the torch forward's velocities to 1e-5.

The reference is ``DilatedTCN.forward``'s torch code, switched on in the same process by
``fused_rows = 0``; every shipped checkpoint (all plain point-mass trunks), padded scenes with
different counts per row and an empty scene, shared and per-row flow times. Where the fused path
does not apply (gradients, float64, too many rows, autocast) the forward is the torch code's, bit
for bit; changed weights are seen."""
import numpy as np
import pytest
import torch

import lit_symplan.models.fused_tcn as fused_module
from lit_symplan import Planner
from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.geometry.scene import Scene
from lit_symplan.presets import shipped_checkpoint

SHIPPED = ["fast_cpu", "best_cpu", "reduced_cpu", "world_cpu", "reduced_recipe_cpu", "world_recipe_cpu"]


def _queries(B, seed):
    """B queries of environments 250-252 (stacked and padded), waypoints near their straight lines."""
    problems = heldout_problems(envs=[250, 251, 252], pairs=2)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(problems), size=B)
    scenes = [make_scene(problems[i].env_index) for i in pick]
    if B > 2:                                            # a row with no obstacle at all
        scenes[1] = Scene(*(np.zeros((0,) + a.shape[1:]) for a in
                            (scenes[1].sphere_centers, scenes[1].sphere_radii, scenes[1].box_centers,
                             scenes[1].box_half_extents, scenes[1].box_rotations)))
    s = torch.tensor(np.stack([problems[i].start for i in pick]), dtype=torch.float32)
    g = torch.tensor(np.stack([problems[i].goal for i in pick]), dtype=torch.float32)
    tau = torch.linspace(0, 1, 64)[None, :, None]
    noise = torch.randn(B, 64, 3, generator=torch.Generator().manual_seed(seed))
    x = s[:, None] + (g - s)[:, None] * tau + 0.15 * noise
    return x, Scene.stack(scenes).to_torch(dtype=torch.float32), s, g


def _both(planner, x, t, scene, s, g):
    """(fused, torch) field outputs of the same call."""
    net = planner.field.network
    with torch.no_grad():
        net.fused_rows = 0
        ref = planner.field(x, t, scene, s, g)
        net.fused_rows = fused_module.FUSED_ROWS
        assert not fused_module.fused_reason(net, x, t, planner.field.frame.to_frame(x, scene, s, g)[2])
        return planner.field(x, t, scene, s, g), ref


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_checkpoint_fused_equals_torch(name):
    planner = Planner.from_checkpoint(shipped_checkpoint(name))
    for B, seed in ((1, 0), (1, 1), (4, 2)):
        x, scene, s, g = _queries(B, seed)
        for t in (torch.full((1,), 0.0).expand(B), torch.full((1,), 0.5).expand(B),
                  torch.linspace(0.1, 0.9, B)):                    # shared and per-row flow times
            got, ref = _both(planner, x, t, scene, s, g)
            assert ref.abs().max() > 1e-2                         # a field that is not trivially 0
            torch.testing.assert_close(got, ref, rtol=0, atol=1e-5)


def test_a_changed_weight_is_seen_and_the_comparison_sees_it():
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    net = planner.field.network
    x, scene, s, g = _queries(1, 3)
    t = torch.zeros(1)
    before, _ = _both(planner, x, t, scene, s, g)
    with torch.no_grad():                                          # in place, as an optimiser step
        net.blocks[2].out.weight.mul_(1.5)          # after the norm, so the field moves
    got, ref = _both(planner, x, t, scene, s, g)
    assert (got - before).abs().max() > 1e-3                      # negative control: it moved
    torch.testing.assert_close(got, ref, rtol=0, atol=1e-5)
    net.head[2] = torch.nn.Conv1d(net.channels, 3, 1)             # a new module, not an in-place write
    got, ref = _both(planner, x, t, scene, s, g)
    torch.testing.assert_close(got, ref, rtol=0, atol=1e-5)
    with torch.no_grad():                                          # a time-embedding weight: the time part
        net.time.mlp[0].bias.add_(0.3)
    got, ref = _both(planner, x, t, scene, s, g)
    torch.testing.assert_close(got, ref, rtol=0, atol=1e-5)


def test_where_it_does_not_apply_the_forward_is_the_torch_code():
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    net, frame = planner.field.network, planner.field.frame
    x, scene, s, g = _queries(1, 4)
    t = torch.zeros(1)
    cond = frame.to_frame(x, scene, s, g)[2]
    calls = []
    import lit_symplan.models.field as field_module
    import lit_symplan.models.tcn as tcn
    real_forward, real_field = fused_module.fused_forward, fused_module.fused_field

    def counted(real):
        def run(*a):
            calls.append(1)
            return real(*a)
        return run

    tcn.fused_forward, field_module.fused_field = counted(real_forward), counted(real_field)
    try:
        def torch_only():
            net.fused_rows = 0
            out = planner.field(x, t, scene, s, g)
            net.fused_rows = fused_module.FUSED_ROWS
            return out

        with torch.no_grad():
            planner.field(x, t, scene, s, g)
        assert calls == [1]                                        # control: it runs where it applies
        assert "gradients" in fused_module.fused_reason(net, x, t, cond)
        assert "gradients" in fused_module.fused_field_reason(frame, net, x, t)
        assert torch.equal(planner.field(x, t, scene, s, g).detach(), torch_only().detach())
        with torch.no_grad():
            net.fused_rows = 63
            assert "rows" in fused_module.fused_reason(net, x, t, cond)
            net.fused_rows = fused_module.FUSED_ROWS
            with torch.autocast("cpu", dtype=torch.bfloat16):
                assert fused_module.fused_reason(net, x, t, cond) == "autocast"
        assert calls == [1]
        planner.double()
        with torch.no_grad():
            xd, sd, gd, scd = x.double(), s.double(), g.double(), scene.to_torch(dtype=torch.float64)
            assert "float64" in fused_module.fused_reason(net, xd, t.double(), cond)
            a = planner.field(xd, t.double(), scd, sd, gd)
            net.fused_rows = 0
            assert torch.equal(a, planner.field(xd, t.double(), scd, sd, gd))
        assert calls == [1]
    finally:
        tcn.fused_forward, field_module.fused_field = real_forward, real_field


def test_sampling_with_the_fused_path_gives_the_torch_paths():
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    net = planner.field.network
    for p in heldout_problems(envs=[250, 251], pairs=2):
        scene = make_scene(p.env_index)
        out = []
        for rows in (fused_module.FUSED_ROWS, 0):
            net.fused_rows = rows
            out.append(planner.sample(scene, p.start, p.goal, num_samples=2, steps=2,
                                      generator=torch.Generator().manual_seed(0), check_endpoints=False))
        torch.testing.assert_close(out[0], out[1], rtol=0, atol=1e-5)


@pytest.mark.parametrize("name, frame_path", [("fast_cpu", True), ("world_cpu", False)])
def test_the_reduced_frame_runs_as_kernels_and_other_frames_run_the_fused_network(name, frame_path):
    """The Reduced frame's field call is one set of kernels (``fused_field``, the frame included);
    another frame maps in torch and runs ``fused_forward``; both equal the torch field."""
    import lit_symplan.models.field as field_module
    import lit_symplan.models.tcn as tcn
    planner = Planner.from_checkpoint(shipped_checkpoint(name))
    x, scene, s, g = _queries(2, 5)
    t = torch.full((2,), 0.25)
    calls = []
    real_forward, real_field = fused_module.fused_forward, fused_module.fused_field

    def counted(real, what):
        def run(*a):
            calls.append(what)
            return real(*a)
        return run

    tcn.fused_forward = counted(real_forward, "network")
    field_module.fused_field = counted(real_field, "field")
    try:
        got, ref = _both(planner, x, t, scene, s, g)
    finally:
        tcn.fused_forward, field_module.fused_field = real_forward, real_field
    assert calls == (["field"] if frame_path else ["network"])
    torch.testing.assert_close(got, ref, rtol=0, atol=1e-5)
    if frame_path:
        with torch.no_grad(), pytest.raises(ValueError, match="degenerate query"):     # query_frame's error
            planner.field(x, t, scene, s, s.clone())


@pytest.mark.parametrize("name", SHIPPED)
def test_sampling_by_the_fused_sampler_gives_the_torch_samples(name):
    """``fused_sample`` (the prior, the Euler steps and the field as kernels) on the Reduced
    checkpoints (white-noise and bridge priors, FlowMatching and Reflow), at several temperatures,
    step counts and sample counts, equals the torch sampler's samples to 1e-5, and the one-query
    route (``Planner._sample_one``: the same kernels with numpy glue) equals ``fused_sample`` bit for
    bit; on the World frame the torch sampler runs (with the fused network). Each route is counted,
    so the comparisons are of the routes named."""
    import lit_symplan.planner as planner_module
    planner = Planner.from_checkpoint(shipped_checkpoint(name))
    net = planner.field.network
    reduced = type(planner.field.frame).__name__ == "Reduced"
    calls = {"one query": 0, "fused": 0}
    real_one, real_fused = planner_module.sample_arrays, planner_module.fused_sample

    def counted(real, what):
        def run(*a):
            calls[what] += 1
            return real(*a)
        return run

    planner_module.sample_arrays = counted(real_one, "one query")
    planner_module.fused_sample = counted(real_fused, "fused")
    try:
        for (env, pair), (k, steps, temperature) in zip(((250, 0), (251, 1), (252, 0)),
                                                        ((1, 1, 0.5), (3, 2, 1.0), (2, None, 0.8))):
            p = heldout_problems(envs=[env], pairs=pair + 1)[pair]
            scene = make_scene(env)
            out = []
            for rows, one in ((fused_module.FUSED_ROWS, True), (fused_module.FUSED_ROWS, False), (0, True)):
                net.fused_rows, planner.one_query_route = rows, one
                out.append(planner.sample(scene, p.start, p.goal, num_samples=k, steps=steps,
                                          generator=torch.Generator().manual_seed(env),
                                          check_endpoints=False, temperature=temperature))
            net.fused_rows, planner.one_query_route = fused_module.FUSED_ROWS, True
            assert (out[0][:, 1:-1] - out[0][:, :1]).abs().max() > 1e-2       # not the ends repeated
            assert out[0].dtype == out[1].dtype == out[2].dtype == torch.float64
            assert torch.equal(out[0], out[1])
            torch.testing.assert_close(out[0], out[2], rtol=0, atol=1e-5)
    finally:
        planner_module.sample_arrays, planner_module.fused_sample = real_one, real_fused
    assert calls == ({"one query": 3, "fused": 3} if reduced else {"one query": 0, "fused": 0})
