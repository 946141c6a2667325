"""Generated benchmark cases: a seeded truth, a demonstration style, a noise kind.

:func:`generate_case` draws, for one seed, a domain (the box or the shelf), 2
to 7 movable classes with sizes from 1 × 1 to 4 × 2 and 1 to 5 objects each,
and a truth from 1 to 4 rule families (:mod:`parcc.fidelity.families`); then
demonstrations in a style (:mod:`parcc.fidelity.styles`) and, if asked, a
noise kind (:mod:`parcc.fidelity.noise`).  A truth that cannot be
demonstrated (the planner finds no arrangement for the largest inventory, or
the style cannot make one) is drawn again, and the case says how many times
and why (``redraws``).  The same seed gives the same case; the truth of a seed
does not depend on the style, the number of demonstrations or the noise.

Development seeds (0–99) are for designing methods; report seeds (1000 and
up) are for the tables of ``docs/fidelity.md`` only.
"""

from __future__ import annotations

import random as _random
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..logic.ast import Spec
from ..logic.parser import parse_spec
from ..plan import plan
from ..plan.sample import Mixing
from ..scene import Scene
from . import styles as _styles
from .domains import DOMAINS, Domain
from .families import FAMILIES, Draft, locate_default
from .measure import make_inventories
from .noise import NOISE

__all__ = ["NAMES", "NOISE_NAMES", "STYLE_NAMES", "Case", "demonstrate", "draw_truth", "generate_case"]

#: The styles, in the order that ``--styles all`` cycles through them by seed.
STYLE_NAMES = ("uniform", "projection", "tidy", "sequential", "jittered")
NOISE_NAMES = ("none", *NOISE)
#: Class names that generated cases draw from.
NAMES = ("Cup", "Lid", "Book", "Pen", "Jar", "Can", "Tool", "Part", "Crate", "Ball", "Fork", "Plate", "Bowl",
         "Card", "Dice", "Tube")
#: Null scenes of a tidy case: as many as the study's training demonstrations.
NULL_SCENES = 5
#: Seconds the planner gets to show that the largest inventory can be arranged.
CHECK_TIME = 3.0
#: Redraws before a seed gives up.
MAX_REDRAWS = 50


@dataclass(frozen=True)
class Case:
    """One generated case.

    ``demos`` are the demonstrations (noise applied), ``clean`` the same
    before noise; ``null`` the same person's unprompted arrangements (tidy
    cases only; usable as ``nonspec``); ``counts`` the range of objects per
    class in inventories; ``families`` the families in the truth (drawn, then
    the default locations); ``redraws`` how many truths were drawn and
    rejected before this one, and ``reasons`` why.
    """

    seed: int
    domain: str
    truth: Spec
    template: Scene
    sizes: dict[str, tuple[int, int]]
    counts: dict[str, tuple[int, int]]
    demos: list[Scene]
    clean: list[Scene]
    null: list[Scene]
    families: tuple[str, ...]
    style: str
    base_style: str
    noise: str
    redraws: int = 0
    reasons: tuple[str, ...] = ()
    mixing: tuple[Mixing, ...] = ()
    extra: Mapping = field(default_factory=dict)

    def inventories(self, n: int, seed: int, *, sparse: bool = False) -> list[Scene]:
        """``n`` fresh inventories of this case (counts in the case's ranges), reproducible by ``seed``."""
        return make_inventories(self.template, self.sizes, n, seed, self.counts, sparse=sparse)


def draw_truth(rng: _random.Random, domain: Domain | None = None) -> Draft:
    """A random truth: domain, classes, sizes, counts and 1 to 4 families (not yet checked)."""
    if domain is None:
        domain = DOMAINS["box" if rng.random() < 2 / 3 else "shelf"]()
    k = rng.randint(2, 7 if domain.name == "box" else 5)
    classes = sorted(rng.sample(NAMES, k))
    sizes, counts = {}, {}
    for c in classes:
        w, h = rng.randint(1, 4), rng.randint(1, 2)
        if rng.random() < 0.25:
            w, h = h, w
        sizes[c] = (w, h)
        lo = rng.randint(1, 3)
        counts[c] = (lo, rng.randint(lo, min(5, lo + 2)))
    # keep the largest inventory to at most half the area where things go
    while sum(counts[c][1] * sizes[c][0] * sizes[c][1] for c in classes) > domain.free_area / 2:
        c = max(classes, key=lambda c: counts[c][1] * sizes[c][0] * sizes[c][1])
        lo, hi = counts[c]
        if hi > 1:
            counts[c] = (min(lo, hi - 1), hi - 1)
        else:
            w, h = sizes[c]
            sizes[c] = (max(1, w - 1), max(1, h - 1)) if w * h > 1 else (1, 1)
            if w * h == 1:
                break
    d = Draft(domain, classes, sizes, counts)
    want = rng.randint(1, 4)
    names = list(domain.families)
    for _ in range(4 * want):
        if len(d.families) == want:
            break
        name = rng.choice(names)
        if FAMILIES[name](d, rng):
            d.families.append(name)
    before = set(d.placement)
    locate_default(d)
    if set(d.placement) - before and domain.default_location not in d.families:
        d.families.append(domain.default_location)
    return d


def _largest(template: Scene, sizes, counts) -> Scene:
    return make_inventories(template, sizes, 1, 0, {c: (hi, hi) for c, (_, hi) in counts.items()})[0]


def generate_case(seed: int, *, style: str | None = None, demos: int = 8, noise: str = "none",
                  domain: str | None = None) -> Case:
    """The case of ``seed``: a demonstrable truth with ``demos`` demonstrations in ``style``.

    ``style`` defaults to ``STYLE_NAMES[seed % 5]``; ``noise`` is one of
    ``none``, ``move``, ``missing``, ``extra``, ``two``.
    """
    style = STYLE_NAMES[seed % len(STYLE_NAMES)] if style is None else style
    if style not in STYLE_NAMES:
        raise ValueError(f"unknown style {style!r}; known: {', '.join(STYLE_NAMES)}")
    if noise not in NOISE_NAMES:
        raise ValueError(f"unknown noise {noise!r}; known: {', '.join(NOISE_NAMES)}")
    reasons: list[str] = []
    for attempt in range(MAX_REDRAWS):
        rng = _random.Random(f"truth:{seed}:{attempt}")
        dom = DOMAINS[domain]() if domain else None
        d = draw_truth(rng, dom)
        truth = parse_spec(d.text())
        template = d.domain.template
        p = plan(truth, _largest(template, d.sizes, d.counts), count=1, seed=seed, time_limit=CHECK_TIME, effort=0)
        if not p.ok:
            reasons.append(f"plan {p.status}")
            continue
        srng = _random.Random(f"style:{seed}:{attempt}")
        base = _base(style, srng)
        mixing: list[Mixing] = []
        try:
            made, null = _demonstrate(truth, template, d.sizes, d.counts, style, base, demos, srng, mixing)
        except _styles.StyleFailed as e:
            reasons.append(f"style {base}: {e}")
            continue
        clean = list(made)
        if noise != "none":
            try:
                made = NOISE[noise](made, truth, srng.randrange(2**31))
            except RuntimeError as e:
                reasons.append(f"noise {noise}: {e}")
                continue
        return Case(seed, d.domain.name, truth, template, dict(d.sizes), dict(d.counts), made, clean, null,
                    tuple(d.families), style, base, noise, attempt, tuple(reasons), tuple(mixing))
    raise RuntimeError(f"seed {seed}: no demonstrable truth in {MAX_REDRAWS} draws ({'; '.join(reasons[-3:])})")


def _base(style: str, srng: _random.Random) -> str:
    """The style that makes a case's demonstrations: a jittered case's is drawn, first from ``srng``."""
    return style if style != "jittered" else srng.choice(("uniform", "projection", "tidy", "sequential"))


def _demonstrate(truth: Spec, template: Scene, sizes: Mapping[str, tuple[int, int]],
                 counts: Mapping[str, tuple[int, int]], style: str, base: str, demos: int, srng: _random.Random,
                 mixing: list[Mixing], unprompted: bool = True) -> tuple[list[Scene], list[Scene]]:
    """(demonstrations of ``truth`` in ``style`` on ``demos`` inventories, the unprompted arrangements of tidy
    cases unless ``unprompted`` is false), everything drawn from ``srng`` in one order (:func:`demonstrate`
    replays it; the unprompted arrangements come last, so leaving them out changes nothing before them)."""
    invs = make_inventories(template, sizes, demos, seed=srng.randrange(2**31), counts=counts)
    sseed = srng.randrange(2**31)
    null: list[Scene] = []
    if base == "uniform":
        made = _styles.uniform(truth, invs, sseed, mixing=mixing)
    elif base == "tidy":
        habit = _styles.Habit(srng.randrange(8))
        made = _styles.tidy(truth, invs, sseed, habit=habit)
        if unprompted:
            null_invs = make_inventories(template, sizes, NULL_SCENES, seed=srng.randrange(2**31), counts=counts)
            null = _styles.tidy_null(null_invs, sseed, habit=habit)
    else:
        made = _styles.STYLES[base](truth, invs, sseed)
    if style == "jittered":
        made = _styles.jittered(truth, made, sseed + 1)
        if null:
            null = _styles.jittered(Spec(()), null, sseed + 2)
    return made, null


def demonstrate(case: Case, truth: Spec) -> list[Scene]:
    """The demonstrations the case's person would have made under ``truth`` instead: the same inventories,
    style and random streams, before noise (with ``case.truth`` itself, ``case.clean``).

    What they show is what a rule adds to a style: demonstrations made without one of the truth's
    statements that keep it anyway carry no sign of it (``bench/bench_identify.py``).  Raises
    :class:`parcc.fidelity.styles.StyleFailed` when the style cannot demonstrate ``truth``.
    """
    srng = _random.Random(f"style:{case.seed}:{case.redraws}")
    base = _base(case.style, srng)
    made, _ = _demonstrate(truth, case.template, case.sizes, case.counts, case.style, base, len(case.clean), srng,
                           [], unprompted=False)
    return made
