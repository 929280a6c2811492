"""Expert data: generation for every state space (``data.generate.generate``: resumable shards
+ manifest; per-space parts in ``expert_data``), reading (``load_dataset_index``, ``load_shard``),
checking (``verify_dataset``), the output lock (``output_lock``), and the Lightning
``ExpertDataModule``. Everything loads lazily, so generation workers never import lightning.
"""

_LAZY = {
    "ExpertDataModule": ".datamodule",
    "GenerateConfig": ".config",
    "load_config": ".config",
    "load_dataset_index": ".manifest",
    "DatasetIndex": ".manifest",
    "verify_dataset": ".verify",
    "load_shard": ".shards",
    "save_shard": ".shards",
    "output_lock": ".lock",
    "OutputLocked": ".lock",
}


def __getattr__(name):
    # The DataModule imports lightning (~3 s); load it only when asked for (generate workers never are).
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(name)


__all__ = list(_LAZY)
