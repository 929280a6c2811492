# Rigid L-body expert data at CPU scale (used by configs/cells/rigid/*_cpu runs).
space: se3          # the rigid L body: pose shards (lit_symplan.data.rigid_generate)
seed: 0
envs: "0-29"
pairs_per_env: 40
runs_per_pair: 2
reversals: true
expert: {refine_iters: 20}   # RRT-Connect: 100,000 iterations, 10 s safety net
out: data/rigid_cpu
