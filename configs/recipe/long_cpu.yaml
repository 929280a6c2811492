# The training recipe that fits (RESULTS.md "Why it underfits"), composed after a cell and a
# scale file:  fit --config configs/cells/<cell>.yaml --config configs/scale/cpu.yaml
#                  --config configs/recipe/long_cpu.yaml
# What it changes, each measured on the one-environment rung: a 3x learning rate, bf16
# autocast (1.4x the samples/s of fp32 on an AMX CPU, same free rate), many more steps, and a
# checkpoint of the latest state every epoch so a long run can be resumed where it stopped.
trainer:
  max_epochs: 40
  precision: bf16-mixed
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {filename: latest, monitor: null, save_top_k: 1, every_n_epochs: 1,
                  enable_version_counter: false}
model:
  lr: 3.0e-3
