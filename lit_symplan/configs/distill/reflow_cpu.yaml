# Reflow distillation of the shipped planner into a one- or two-step sampler (objectives/reflow.py).
# Couplings first (the teacher's prior draws x0 and its 8-step flow of them, 60 training
# environments x 200 pairs x 4 draws):
#   python -m lit_symplan couplings --ckpt checkpoints/best_cpu.ckpt --out data/couplings_cpu --draws 4
# then the student, the teacher's cell and scale with this file last:
#   python -m lit_symplan fit --config configs/cells/reduced_local.yaml --config configs/scale/cpu.yaml \
#     --config configs/recipe/cpu.yaml --config configs/distill/reflow_cpu.yaml
# The student starts from the teacher's weights and keeps its prior (the couplings' law, checked).
data:
  class_path: lit_symplan.data.couplings.CouplingDataModule
  init_args: {root: data/couplings_cpu, val_envs: 2, batch_size: 128}
model:
  name: reduced_local_reflow
  init_from: checkpoints/best_cpu.ckpt
  # Hybrid.from_checkpoint on the student: 1 sample of 1 step at T 0.5, then a 5-iteration CHOMP
  # polish (chosen on envs 200-249: the fastest median whose clearance reaches the expert's)
  hybrid_samples: 1
  hybrid_steps: 1
  hybrid_temperature: 0.5
  hybrid_polish: 5
  objective:
    class_path: lit_symplan.objectives.Reflow
    init_args: {steps: 2, prior_std: 0.2, prior_modes: 8}
  lr: 1.0e-3
  warmup_steps: 100
trainer:
  max_epochs: 12
