"""Reflow (Liu, Gong & Liu 2023, "Flow straight and fast"): flow matching on a teacher's couplings.

A trained flow maps each prior draw x0 to a trajectory x1 = Phi(x0) by its ODE. Training a student
with the same loss on the pairs (x0, Phi(x0)) instead of independent (x0, x1) gives a flow whose
paths are straighter, so one or two Euler steps land near where the teacher's eight do:

    x_t = (1 - t) x0 + t Phi(x0),  u = Phi(x0) - x0,   loss = E || v(x_t, t | P) - u ||^2

The couplings come from ``lit_symplan.data.couplings`` (``python -m lit_symplan couplings``);
the student starts from the teacher's weights (``PlannerModule(init_from=...)``) and samples as
any flow does, with the step count it was distilled for. Its prior must be the teacher's, which
the coupling data module checks. The objective is ``FlowMatching`` in every other respect, so a
distilled checkpoint works wherever a checkpoint does.
"""
from __future__ import annotations

import torch

from .flow_matching import FlowMatching


class Reflow(FlowMatching):
    """``FlowMatching`` whose training pairs are coupled: ``batch["x0"]`` is the prior draw the
    teacher integrated into ``batch["paths"]``. Default 2 sampling steps."""

    def __init__(self, steps: int = 2, **kwargs):
        super().__init__(steps=steps, **kwargs)

    def __repr__(self) -> str:
        return "Reflow" + super().__repr__()[len("FlowMatching"):]

    def training_prior(self, batch: dict, generator: torch.Generator | None, space) -> torch.Tensor:
        if "x0" not in batch:
            raise ValueError("Reflow trains on couplings (batches with 'x0', the teacher's prior draw): "
                             "use lit_symplan.data.CouplingDataModule on `python -m lit_symplan couplings` "
                             "output")
        return batch["x0"]
