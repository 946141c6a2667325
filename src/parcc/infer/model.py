"""The generative model of demonstrations that ``--method bayes`` inverts.

A demonstration of an inventory under the intended specification φ is an
arrangement drawn from the base distribution q₀ restricted to the arrangements
that satisfy φ; each object is, independently with probability η
(``noise``), misplaced: put where q₀ alone would put it, ignoring φ.  q₀ places
each object on its places (:mod:`parcc.infer.positions`: a grid off the
fixed objects, with a share ρ of the mass on places touching another object,
ρ estimated from the demonstrations).

The evidence that a clause c belongs to φ is read one object at a time, with
every other object where the person put it (a pseudo-likelihood): for object
o whose places that keep φ have q₀-mass ``m_φ`` (the share of its places),
``m_c`` of it keeping c as well,

* o satisfies c (and φ): ``((1-η)/m_c + η) / ((1-η)/m_φ + η)``, the size
  principle with noise: the less room a rule leaves, the more a demonstration
  that keeps to it says;
* o breaks c but keeps φ: ``η / ((1-η)/m_φ + η)``: under φ ∧ c it must have
  been misplaced;
* o breaks φ: 1 (misplaced under both).

A clause that φ already implies for o (``m_c = m_φ``) earns nothing there.
A clause that one relation between two objects of its class keeps for both
(``EC_E(A, A) | EC_W(A, A)``) has that relation read from each end: its
summed evidence is halved (:func:`parcc.infer.search.score`).

With the person's unprompted arrangements (made with no rules to keep: the
study's training demonstrations), c may instead be a *habit*: kept at a rate
f of the person's own, read from those arrangements (f ~ Beta(1/2, 1/2)
before them).  A rule and a habit each have the prior of a statement of
their length; the posterior log-odds that c is a rule is then
:func:`rule_log_odds`, and a clause that the person keeps unprompted as often
as in the demonstrations earns nothing as a rule: it is reported as a
preference.

The prior charges ``cost`` nats per literal, the same for every clause of one
length; the posterior log-odds that c belongs to φ is the summed log ratio
minus that cost.  (A prior that expects one rule among the N clauses alike,
log-odds ``-log N``, was measured on development seeds and lost 0.2 of intent:
see docs/inference.md.)

>>> round(object_log_ratio(m_c=0.01, m_phi=1.0, satisfied=True, noise=0.0), 3)   # log 100
4.605
>>> object_log_ratio(m_c=0.25, m_phi=0.25, satisfied=True, noise=0.02)            # implied: nothing
0.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BayesSettings", "habit_log_ratio", "log_ratios", "object_log_ratio", "prior_cost", "posterior",
           "rule_log_odds"]


@dataclass(frozen=True)
class BayesSettings:
    """The model's four free parameters (docs/inference.md says where each default comes from), and two others."""

    noise: float = 0.02        # η: the chance that one object is misplaced
    cost: float = 3.0          # prior nats per literal
    max_length: int = 3        # the longest clause considered
    cells: int = 48            # q₀'s grid: at most this many places per axis of the space
    threads: int = 2           # not the model's: the shortened view's solver threads
    # Not the model's either: a switch of the search space.  Off, the search
    # considers no "no A touches a B" hypotheses at all (the studio's negation box).
    never_touches: bool = True
    # The user's, not the model's (--support S): a rule may be broken in up to
    # a share 1 - S of the demonstrations with its class.  Below 1, a
    # disjunction gives way to any part of it that still holds on S of them,
    # and η is at least 1 - S (docs/inference.md, "Rules with exceptions").
    support: float = 1.0


def object_log_ratio(*, m_c: float, m_phi: float, satisfied: bool, noise: float) -> float:
    """log P(o | φ ∧ c) / P(o | φ) for one object (module docstring); masses are q₀'s."""
    eta = noise
    base = (1.0 - eta) / m_phi + eta
    if satisfied:
        return math.log(((1.0 - eta) / max(m_c, 1e-300) + eta) / base)
    return math.log(eta / base) if eta > 0 else -math.inf


def log_ratios(m_c: np.ndarray, m_phi: np.ndarray, satisfied: np.ndarray, noise: float) -> np.ndarray:
    """:func:`object_log_ratio` for many objects at once (arrays of one length).

    >>> log_ratios(np.array([0.01, 0.5]), np.array([1.0, 1.0]), np.array([True, False]), 0.0).round(3)
    array([4.605,  -inf])
    """
    eta = noise
    base = (1.0 - eta) / m_phi + eta
    with np.errstate(divide="ignore"):
        kept = np.log(((1.0 - eta) / np.maximum(m_c, 1e-300) + eta) / base)
        broke = np.log(eta / base) if eta > 0 else np.full(base.shape, -np.inf)
    return np.where(satisfied, kept, broke)


def prior_cost(literals: int, settings: BayesSettings) -> float:
    """The prior's charge, in nats, for a hypothesis of ``literals`` literals."""
    return settings.cost * literals


def posterior(log_odds: float) -> float:
    """The posterior probability from posterior log-odds."""
    z = max(min(log_odds, 50.0), -50.0)
    return 1.0 / (1.0 + math.exp(-z))


def habit_log_ratio(keeps: np.ndarray, m_c: np.ndarray, m_phi: np.ndarray, a: float, b: float) -> float:
    """log P(objects | c is a habit) / P(objects | chance), the habit's keeping rate f ~ Beta(a, b).

    Under a habit an object keeps c with chance f, wherever in c's places
    (q₀ restricted to them); under chance it keeps c with chance m_c / m_φ.
    The place terms are those of the size principle; f integrated out gives
    the beta-binomial's ``betaln(a + K, b + N - K) - betaln(a, b)`` for K of
    N objects keeping c.  Noise-free: f already allows for exceptions.

    Four objects keep a clause that leaves half their places; f unknown
    (Jeffreys): 4 log 2 + log(1/2 · 3/2 · 5/2 · 7/2 / 4!)

    >>> round(habit_log_ratio(np.array([True] * 4), np.full(4, 0.5), np.ones(4), 0.5, 0.5), 3)
    1.476
    """
    k, n = int(keeps.sum()), int(keeps.size)
    with np.errstate(divide="ignore"):
        place = np.where(keeps, np.log(m_phi / np.maximum(m_c, 1e-300)),
                         np.log(m_phi / np.maximum(m_phi - m_c, 1e-300)))
    return float(_betaln(a + k, b + n - k) - _betaln(a, b) + place.sum())


def _betaln(a: float, b: float) -> float:
    """log B(a, b) (the core install has no SciPy)."""
    return math.lgamma(a) + math.lgamma(b) - math.lgamma(a + b)


def rule_log_odds(rule: float, habit_before: float, habit_after: float, cost: float) -> tuple[float, float]:
    """(posterior log-odds that c is a rule, P(c is a habit | all, not a rule)), given the person's
    unprompted arrangements.

    ``rule`` is the demonstrations' log ratio for the rule against chance,
    ``habit_before`` the unprompted arrangements' for a habit against chance
    (f ~ Beta(1/2, 1/2)), ``habit_after`` the demonstrations' for the habit
    given them (f's posterior).  Rule and habit each have the prior odds
    ``exp(-cost)`` of a statement of their length.  The unprompted
    arrangements say nothing about a rule, so P(R | D, U) / P(not R | D, U)
    = exp(rule - cost) / (P(H | U) exp(habit_after) + P(not H | U)): a clause
    the person keeps unprompted as often as in the demonstrations earns
    nothing as a rule.

    >>> round(rule_log_odds(10.0, -50.0, 5.0, 3.0)[0], 3)      # no habit: the rule's own log-odds
    7.0
    """
    log_h = -np.logaddexp(0.0, -(habit_before - cost))          # log P(H | U)
    log_not_h = -np.logaddexp(0.0, habit_before - cost)         # log P(not H | U)
    log_rest = float(np.logaddexp(log_h + habit_after, log_not_h))
    return rule - cost - log_rest, float(np.exp(log_h + habit_after - log_rest))
