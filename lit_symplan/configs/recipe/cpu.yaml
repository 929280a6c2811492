# The training recipe that fits (RESULTS.md "Why it underfits"), composed after a cell and a
# scale file:
#   fit --config configs/cells/<cell>.yaml --config configs/scale/cpu.yaml --config configs/recipe/cpu.yaml
# The paper's cells without this file stay exactly as they were (white-noise prior, lr 1e-3,
# fp32). What it changes, each measured one knob at a time on the one-environment rung:
#   * the smooth bridge prior (FlowMatching prior_modes=8) instead of white noise: the cause of
#     the underfitting (world_local, one environment: 43.2% -> 69.8% free on new pairs);
#   * a 3x learning rate (3e-3);
#   * the network in bf16 where the hardware runs it natively (model.precision auto): 1.4x the
#     samples/s of fp32 on an AMX CPU; fp32 on a CPU without AMX / AVX512-BF16, where bf16 is
#     emulated and several times slower (BENCHMARKS.md "Precision by hardware");
#   * more steps: 40 epochs by default here (--trainer.max_epochs to change it).
# Every run writes last.ckpt at the end of every epoch (the final state; resume a stopped run
# with --ckpt_path last) and best-*.ckpt (the best validation loss).
trainer:
  max_epochs: 40
  precision: 32-true
model:
  precision: auto
  lr: 3.0e-3
  objective:
    init_args: {prior_modes: 8}
