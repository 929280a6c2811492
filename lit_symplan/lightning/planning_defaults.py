"""The hybrid settings a checkpoint records (``hybrid_samples`` / ``hybrid_steps`` /
``hybrid_temperature`` / ``hybrid_polish``): checked once here, read by ``PlannerModule`` and by
``Planner.from_checkpoint`` (which rebuilds a model without the LightningModule)."""
from __future__ import annotations

#: Planner.planning_defaults key <- the hyper-parameter that records it
PLANNING_KEYS = {"samples": "hybrid_samples", "steps": "hybrid_steps", "temperature": "hybrid_temperature",
                 "polish": "hybrid_polish"}


def check_planning_hparams(hybrid_samples=None, hybrid_steps=None, hybrid_temperature=None,
                           hybrid_polish=None) -> None:
    """ValueError naming the first recorded hybrid setting that is out of range (None: not recorded)."""
    for key, value, least in (("hybrid_samples", hybrid_samples, 1), ("hybrid_steps", hybrid_steps, 1),
                              ("hybrid_polish", hybrid_polish, 0)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < least):
            raise ValueError(f"{key} must be an integer >= {least} or null, got {value!r}")
    if hybrid_temperature is not None:
        from ..objectives.prior import check_temperature
        try:
            check_temperature(hybrid_temperature)
        except ValueError as e:
            raise ValueError(f"hybrid_temperature: {e}") from None


def planning_defaults(hparams: dict) -> dict:
    """{"samples", "steps", "temperature", "polish"}: those of ``hparams`` that are set, checked."""
    check_planning_hparams(**{h: hparams.get(h) for h in PLANNING_KEYS.values()})
    return {k: hparams[h] for k, h in PLANNING_KEYS.items() if hparams.get(h) is not None}
