"""The config of ``plan-sweep`` (:class:`SweepConfig`) and its seed lists (:func:`parse_seeds`).

The pairs' default and their check come from the registries of planners and models
(:func:`ocgp.experiments.plan.models.plan_pairs`) when the config is built, so a model or
planner registered there is swept without a change here; the grid's items are
checked for form here and expanded against the episode config by
:func:`ocgp.experiments.sweep.grid.expand_grid`.

Key forms: ``--set`` takes the sweep's keys, where an episode key is written
``episode.safe.threshold_deg=7``; ``--grid`` takes episode keys, ``safe.threshold_deg=7,10``.
Each also takes the other's spelling: :func:`sweep_override` gives a ``--set`` item the
``episode.`` prefix when its first key is an episode key and not one of the sweep's own
(``pairs``, ``seeds``, ``jobs``, ... are never read as episode keys), and the grid's items
are written without the prefix (:func:`~ocgp.experiments.sweep.grid.canonical_grid`), so the
run's ``config.toml`` names every key one way. ``seed``, ``planner`` and ``model``, which the
sweep sets per episode from ``seeds`` and ``pairs``, are refused in ``--set`` with the
spelling that does what was meant.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Literal, Self

from pydantic import model_validator

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.plan.models import MODELS, PLANNERS, plan_pairs
from ocgp.experiments.sweep.backends import parse_address
from ocgp.experiments.sweep.grid import (
    EPISODE_KEYS,
    EPISODE_PREFIX,
    GRID_EXAMPLE,
    SET_BY_SWEEP,
    canonical_grid,
    episode_key,
    parse_grid,
)
from ocgp.experiments.sweep.size import MAX_SWEEP_EPISODES
from ocgp.io.config import config_class, setting

__all__ = ["SWEEP_KEYS", "SweepConfig", "grid_items", "parse_seeds", "sweep_override"]


@config_class
class SweepConfig:
    """``ocgp experiment plan-sweep``: every planner/model pair on every seed."""

    seeds: str = setting(default="0-19", help="seeds, e.g. 0-19 or 0,3,5-7")
    pairs: list[str] = setting(default_factory=lambda: list(plan_pairs()),
                               help="planner/model pairs: " + ", ".join(plan_pairs()))
    jobs: int = setting(default=0, ge=0, le=64,
                        help="worker processes (0: all cores); ray: CPUs of the local cluster")
    backend: Literal["local", "ray"] = setting(
        default="local", help="local (worker processes) or ray (Ray tasks, local or a cluster)")
    address: str = setting(
        default="", help="ray: address HOST:PORT of a running cluster to join (empty: start "
                         "a local one)")
    grid: list[str] = setting(
        default_factory=list,
        help="episode keys swept as extra columns, each 'key=v1,v2' (e.g. "
             "'safe.threshold_deg=7,10'; an 'episode.' prefix is dropped); the sweep runs their "
             "product x pairs x seeds")
    lifelong: bool = setting(
        default=False,
        help="lifelong sequences instead of pairs: the seeds split into chains run in seed "
             "order, each chain with its own model library (the episode's planner and model; "
             "docs/priors.md)")
    chains: int = setting(default=1, ge=1, le=64,
                          help="lifelong: independent chains the seeds are split into "
                               "(contiguous blocks), run in parallel")
    baseline: bool = setting(
        default=True,
        help="lifelong: also run every scene with fresh models (no library), the comparison")
    episode: PlanConfig = setting(default_factory=lambda: PlanConfig(figures=False))

    @model_validator(mode="after")
    def _check_pairs_and_seeds(self) -> Self:
        """Every pair known and named once; the seeds readable (:func:`parse_seeds`); the
        grid's items of the form key=v1,v2 over episode keys, written without the
        ``episode.`` prefix (:func:`grid_items`); an address only for Ray."""
        known = list(plan_pairs())
        if not self.pairs:
            raise ValueError(f"pairs is empty; expected some of {known}")
        bad = [p for p in self.pairs if p not in known]
        if bad:
            raise ValueError(f"pairs has {bad[0]!r}; expected some of {known}")
        twice = sorted({p for p in self.pairs if self.pairs.count(p) > 1})
        if twice:
            raise ValueError(f"pairs names {twice[0]!r} twice; name each pair once")
        self._check_displacement_pairs()
        parse_seeds(self.seeds)
        self.grid = grid_items(self.grid)
        if self.address and self.backend != "ray":
            raise ValueError(f"address={self.address!r} is a Ray cluster's; it needs "
                             "backend = \"ray\" (--backend ray)")
        if self.address:
            parse_address(self.address)
        return self


    def _check_displacement_pairs(self) -> None:
        """With ``episode.displacement_bound``, every pair whose planner uses a model must
        plan on one of each object's outcome (one line naming the pair)."""
        if self.episode.displacement_bound is None:
            return
        usable = [n for n, k in MODELS.items() if k.outcomes]
        for pair in self.pairs:
            planner, _, model = pair.partition("/")
            if PLANNERS[planner].uses_model and not MODELS[model or self.episode.model].outcomes:
                raise ValueError(
                    f"pairs has {pair!r}, but episode.displacement_bound needs a model of each "
                    f"object's outcome ({', '.join(usable)}); choose pairs such as "
                    f"{[p for p in plan_pairs() if p.partition('/')[2] in usable or '/' not in p]}")


SWEEP_KEYS = frozenset(f.name for f in fields(SweepConfig))
"""The sweep config's own top-level keys (``seeds``, ``pairs``, ``jobs``, ..., ``episode``)."""


def sweep_override(item: str) -> str:
    """A ``--set`` item of ``plan-sweep`` as the sweep config spells it: an episode key
    without the prefix gets it (``"safe.threshold_deg=7"`` -> ``"episode.safe.threshold_deg=7"``);
    a key of the sweep's own (:data:`SWEEP_KEYS`), a prefixed one and an unknown one are kept
    (the config engine names an unknown key, with a 'did you mean').

    ``seed``, ``planner`` and ``model``, with or without the prefix, are refused (the sweep
    sets them for every episode, from ``seeds`` and ``pairs``, and would overwrite them): a
    one-line :class:`ConfigError` naming the key and the spelling to use.
    """
    key, eq, value = str(item).partition("=")
    key = key.strip()
    head = key.split(".", 1)[0]
    # With or without the prefix, the keys the sweep sets for every episode are refused:
    # the sweep would overwrite what they say.
    bare = episode_key(key)
    if eq and bare in SET_BY_SWEEP:
        key = bare
    elif not eq or head in SWEEP_KEYS or head not in EPISODE_KEYS:
        return str(item)
    if key in SET_BY_SWEEP:
        seeds = value.strip() or "0-19"
        instead = (f"--seeds {seeds} (or --set seeds={seeds})" if key == "seed"
                   else "--set 'pairs=[...]' with some of " + ", ".join(plan_pairs()))
        raise ConfigError(f"--set: key {key!r} is ambiguous in plan-sweep: the sweep sets every "
                          f"episode's {key} from {SET_BY_SWEEP[key].split(' ')[0]}; write "
                          f"{instead}")
    return f"{EPISODE_PREFIX}{key}={value}"


def grid_items(items: list[str]) -> list[str]:
    """The grid's items checked (:func:`~ocgp.experiments.sweep.grid.parse_grid`: the form
    key=v1,v2, no key twice, none the sweep sets itself) and written as the episode spells
    its keys (``episode.safe.beta=2,3`` -> ``safe.beta=2,3``). A key of the sweep's own
    (``pairs=...``) is a one-line :class:`ConfigError`: the grid sweeps episode keys."""
    canonical = canonical_grid(list(items))
    for axis in parse_grid(canonical):
        head = axis.key.split(".", 1)[0]
        if head in SWEEP_KEYS and head not in EPISODE_KEYS:
            raise ConfigError(f"--grid: key {axis.key!r} is the sweep's, not an episode's; "
                              f"give it with --set {axis.key}=..., and the grid episode keys "
                              f"(e.g. --grid {GRID_EXAMPLE})")
    return canonical


def parse_seeds(text: str) -> list[int]:
    """``"0-19"`` or ``"0,3,5-7"`` -> list of ints; an error names the bad part, and a seed
    named twice is an error (it would run the same episode twice). More seeds than one sweep
    may run (:data:`~ocgp.experiments.sweep.size.MAX_SWEEP_EPISODES`) are refused before any
    list is made."""
    spans: list[tuple[int, int]] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(v) for v in part.split("-", 1))
                if hi < lo:
                    raise ValueError
            else:
                lo = hi = int(part)
        except ValueError:
            raise InvalidInputError(f"seeds={text!r}: cannot read {part!r}; use e.g. 0-19 "
                                    "or 0,3,5-7") from None
        spans.append((lo, hi))
    if not spans or min(lo for lo, _ in spans) < 0 or max(hi for _, hi in spans) > 2**32 - 1:
        raise InvalidInputError(f"seeds={text!r} must name seeds from 0 to 2**32 - 1")
    count = sum(hi - lo + 1 for lo, hi in spans)
    if count > MAX_SWEEP_EPISODES:
        raise InvalidInputError(f"seeds={text!r} names {count:,} seeds; one sweep runs at "
                                f"most {MAX_SWEEP_EPISODES:,} episodes: split the seeds into "
                                "several sweeps (e.g. --seeds 0-9999, then 10000-19999)")
    seeds = [seed for lo, hi in spans for seed in range(lo, hi + 1)]
    if len(set(seeds)) != len(seeds):
        seen: set[int] = set()
        twice = next(s for s in seeds if s in seen or seen.add(s))  # type: ignore[func-returns-value]
        raise InvalidInputError(f"seeds={text!r} names seed {twice} twice; name each seed once")
    return seeds
