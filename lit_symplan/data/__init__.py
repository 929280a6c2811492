

def __getattr__(name):
    # The DataModule imports lightning (~3 s); load it only when asked for (generate workers never are).
    if name == "ExpertDataModule":
        from .datamodule import ExpertDataModule
        return ExpertDataModule
    raise AttributeError(name)
