# The longer budget, after scale_cpu.yaml (the paper's 155/159-epoch row is each model's best-validation checkpoint;
# on a CPU this is 160 epochs of the CPU-scale data; the best checkpoint is kept).
trainer:
  max_epochs: 160
