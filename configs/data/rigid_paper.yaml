# Rigid L-body expert data at the paper's scale (600 pairs x 30 paths incl. reversals, 250 envs).
space: se3          # the rigid L body: pose shards (lit_symplan.data.rigid_generate)
seed: 0
envs: "0-249"
pairs_per_env: 600
runs_per_pair: 15
reversals: true
expert: {refine_iters: 20}   # RRT-Connect: 100,000 iterations, 10 s safety net
out: data/rigid_paper
