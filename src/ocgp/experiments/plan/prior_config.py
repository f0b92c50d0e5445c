"""The ``prior`` section of a planning episode's config: whether and how the model library's
priors are used (``docs/priors.md``). Everything off by default: a run without it is the
run it always was."""

from __future__ import annotations

from typing import Self

from pydantic import model_validator

from ocgp.io.config import config_class, setting

__all__ = ["PriorConfig"]


@config_class
class PriorConfig:
    """Priors from the model library (``--library DIR``) for objects of a kind it knows."""

    library: bool = setting(
        default=False,
        help="use the library's priors (needs --library DIR; the library is extended after "
             "each episode whether or not this is on)")
    hyperparameters: bool = setting(
        default=False,
        help="with library: the GP hyperparameters meta-learnt over the library's objects of "
             "the same kind (summed marginal likelihoods plus the physical hyper-prior; the "
             "signal std never below gp.signal_std_deg)")
    mean: bool = setting(
        default=False,
        help="with library: the pooled prior mean in the object's frame, whose variance stays "
             "at the from-scratch value where library objects disagree or have no data")
    key_bin: float = setting(
        default=0.01, gt=0, le=0.5, unit="m",
        help="an object's kind is its shape and its sizes rounded to this (never its mass, "
             "friction or centre of mass)")
    max_objects: int = setting(default=100, ge=1, le=10_000,
                               help="at most this many library objects of a kind are used")
    max_points: int = setting(
        default=200, ge=10, le=5000,
        help="each library object's points in the hyperparameter fit (evenly thinned)")
    confidence: float = setting(
        default=0.95, ge=0.5, lt=1.0,
        help="the objects' spread in a cell is taken at this upper confidence bound")
    cell: float = setting(default=1.0, ge=0.25, le=4.0,
                          help="width of the pooled mean's cells, in lengthscales")
    guard_z: float = setting(
        default=4.0, gt=0, le=100,
        help="an observation this many predictive stds from the prior-informed prediction "
             "drops that object's pooled mean (it is unlike its kind)")
    guard_cusum: float = setting(
        default=0.0, ge=0, le=100,
        help="> 0: also drop it once the CUSUM of its standardised prequential residuals "
             "(each less 0.5) passes this; 0: off (docs/priors.md)")

    @model_validator(mode="after")
    def _parts_need_library(self) -> Self:
        for part in ("hyperparameters", "mean"):
            if getattr(self, part) and not self.library:
                raise ValueError(f"prior.{part} = true needs prior.library = true (the part "
                                 "comes from the library)")
        if self.library and not (self.hyperparameters or self.mean):
            raise ValueError("prior.library = true uses nothing: turn on prior.hyperparameters, "
                             "prior.mean or both")
        return self
