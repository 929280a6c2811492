"""A tiny trained checkpoint (one optimizer step on straight-line batches) for the learned-path tests."""
import pytest
import torch
from eval_helpers import straight_batches, tiny_module


@pytest.fixture(scope="session")
def tiny_ckpt(tmp_path_factory):
    import lightning.pytorch as pl
    root = tmp_path_factory.mktemp("tiny_ckpt")
    torch.manual_seed(0)
    trainer = pl.Trainer(max_epochs=1, limit_train_batches=1, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, default_root_dir=root, num_sanity_val_steps=0)
    trainer.fit(tiny_module(), train_dataloaders=straight_batches(1))
    path = root / "tiny.ckpt"
    trainer.save_checkpoint(path)
    return path
