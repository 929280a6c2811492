# The fitting ladder's first rung (docs/experiments/one_environment.md): one environment (env 0) at the
# paper's density, the white-noise prior against the bridge prior, with and without local
# geometry, the adopted recipe otherwise (lr 3e-3, bf16), 25 epochs = 3,500 steps. Each run is
# judged on 100 new pairs in env 0 and on 100 of its own training pairs; validation is env 240,
# another scene, so the final state (last.ckpt) is evaluated, not the best-validation one.
# Data first: python -m lit_symplan generate --config configs/data/one_env.yaml --workers 2
# then:       python -m lit_symplan sweep --grid configs/grids/one_env.yaml --parallel 2
name: one_env
out: runs/one_env_grid
scale: configs/scale/cpu.yaml
cells: [world, world_local]
seeds: [0]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --data.root=data/one_env
  - --data.train_envs=1
  - --data.val_envs=1
  - --trainer.max_epochs=25
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  prior_modes: {arg: --model.objective.init_args.prior_modes, values: ["null", 8]}
evaluate: {envs: "0-0", pairs: 100, samples: 20, steps: 8, seen-envs: true, no-residual: true}
extra_evaluations:
  own: {training-pairs: true}
