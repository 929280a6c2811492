"""The experiment the paper names as its next one, as questions (RESULTS.md section 12): each a few
contrasts between cells, every one an ``orderings.Claim`` measured the way the orderings are (per
seed, the paired bootstrap over environments, judged by a rule that can fail), on the runs of one
training data: the ordinary expert data, or a variant of it (``provenance.data_variant``) whose runs
carry the ordinary cells' names.

The paper's column holds its figure where it reports both cells (Table two-by-two, the mechanism
gains of Fig. 1, and per training-environment count the local-geometry gap of its scaling control);
the world-frame SO(3) cells and the few-directions data are beyond it ("-").

A question on a data variant may also name a cell of the ordinary data, as ``cell + ORDINARY``: its
difference-in-differences then asks whether a treatment is worth more on the variant than on the
ordinary data, the same 500 held-out problems paired by environment.
"""
from __future__ import annotations

from dataclasses import dataclass

from .orderings import Claim

ORDINARY = "@ordinary"    # suffix: this cell trained on the ordinary data, inside a data-variant question


def data_of(name: str, question_data: str | None) -> tuple[str, str | None]:
    """(cell, training data) a question's cell name stands for."""
    if name.endswith(ORDINARY):
        return name[: -len(ORDINARY)], None
    return name, question_data


@dataclass(frozen=True)
class Question:
    text: str                       # the question, short (the paper's sentence)
    claims: tuple[Claim, ...]       # its contrasts, each a row
    data: str | None = None         # the runs' training data: provenance.data_variant's name, None = ordinary
    per_train_envs: bool = False    # one row per training-environment count given, else the paper's 60

    @property
    def cells(self) -> set[str]:
        """The cell names of its contrasts, as written (``cell + ORDINARY`` included)."""
        return {c for cl in self.claims for c in cl.plus + cl.minus}

    def asks(self) -> set[tuple[str, str | None]]:
        """The (cell, training data) pairs its contrasts take runs of."""
        return {data_of(c, self.data) for c in self.cells}


QUESTIONS = (
    Question("Does the SO(3) backbone in the world frame recover what the reduction gives?", (
        Claim("the backbone's gain in the world frame", ("world_equivariant",), ("world",), "-", "positive"),
        Claim("the reduction's gain, beside it", ("reduced",), ("world",), "+36.5", "positive"),
        Claim("the backbone against the reduction (the difference of the two)", ("world_equivariant",),
              ("reduced",), "-", "not_below"))),
    Question("Does equivariance add on top of the reduction?", (
        Claim("the SO(2) backbone on the reduction", ("reduced_so2",), ("reduced",), "+0.15 (converged)",
              "positive"),
        Claim("the world-frame SO(3) model against the reduction + SO(2)", ("world_equivariant",),
              ("reduced_so2",), "-", "none"))),
    Question("Does either survive local geometry?", (
        Claim("the SO(3) backbone, with local geometry", ("world_equivariant_local",), ("world_local",), "-",
              "positive"),
        Claim("the SO(2) backbone, with local geometry", ("reduced_so2_local",), ("reduced_local",), "+2.76",
              "positive"),
        Claim("the frame, with local geometry", ("reduced_local",), ("world_local",), "+24.8", "positive"))),
    Question("With few directions per environment, does the sixth degree of freedom (the roll) need "
             "treatment?", (
                 Claim("roll augmentation, few-directions data", ("reduced_roll_aug",), ("reduced",),
                       "+0.8 (every direction)", "positive"),
                 Claim("the SO(2) backbone, few-directions data", ("reduced_so2",), ("reduced",),
                       "+0.15 (every direction)", "positive"),
                 Claim("roll augmentation is worth more with few directions than with every direction",
                       ("reduced_roll_aug", "reduced" + ORDINARY), ("reduced", "reduced_roll_aug" + ORDINARY),
                       "-", "positive"),
                 Claim("the SO(2) backbone is worth more with few directions than with every direction",
                       ("reduced_so2", "reduced" + ORDINARY), ("reduced", "reduced_so2" + ORDINARY),
                       "-", "positive"),
                 Claim("what one direction per environment costs the plain frame", ("reduced",),
                       ("reduced" + ORDINARY,), "-", "none")),
             data="directions=1"),
    Question("Where does the frame's value beside local geometry stop falling?", (
        # the report prints the paper's figure per count (report.paper.LOCAL_GAP_BY_ENVS)
        Claim("the frame, with local geometry", ("reduced_local",), ("world_local",), "per count",
              "positive"),),
             per_train_envs=True),
)
