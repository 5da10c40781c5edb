"""95 % intervals over a study's seeds that stay inside their metric's domain.

- Proportions (success rates, falls out of trials, a yes/no per seed): the Wilson score interval
  on the trials pooled over the seeds, always inside [0, 1] and never of zero width. A policy's
  seeds are not draws of one success probability, so where the seeds' rates spread more than
  binomial noise would make them, the pooled trials count as fewer (divided by that excess, the
  design effect) and the quantile is Student's t on the seeds' degrees of freedom.
- Positive quantities (errors, costs, powers, times, samples): Student's t on the logarithm, so
  the estimate is the geometric mean and the interval never reaches zero.
- Signed quantities (a mean velocity): Student's t on the values.

Seeds that all gave the same continuous number leave no spread to build an interval from: such
an Interval says so (`spread` False) and ranks nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

Z95 = 1.959964  # two-sided 95 % quantile of the normal
# Student's t, two-sided 95 %, by degrees of freedom (1-30); beyond, the normal's.
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042)

WILSON, LOG_T, T = "Wilson", "t on the log", "t"
METHODS = {
    WILSON: "the pooled rate; Wilson score interval on the trials pooled over seeds, widened by the design effect "
            "where the seeds spread more than binomial noise",
    LOG_T: "the geometric mean over seeds; Student's t on the logarithm (never below zero)",
    T: "the mean over seeds; Student's t",
}


def t95(dof: int) -> float:
    return _T95[dof - 1] if dof <= len(_T95) else Z95


@dataclass(frozen=True)
class Interval:
    estimate: float
    low: float
    high: float
    method: str
    spread: bool = True
    """False: every seed gave the same number, so there is no interval (and no direction)."""

    def separates(self, other: Interval) -> int:
        """+1 if this interval lies wholly above the other, -1 if below, 0 if they overlap or
        either has no spread."""
        if not (self.spread and other.spread):
            return 0
        if self.low > other.high:
            return 1
        if self.high < other.low:
            return -1
        return 0


def wilson(successes: float, trials: float, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (trials may be an effective, fractional count)."""
    p, z2 = successes / trials, z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z / (1 + z2 / trials) * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials))
    return max(0.0, centre - half), min(1.0, centre + half)


def proportion(successes: Sequence[int], trials: Sequence[int]) -> Interval:
    """Successes out of trials per seed -> the pooled rate with its interval (module docstring)."""
    k, n, x = len(trials), sum(trials), sum(successes)
    if n <= 0:
        raise ValueError("a proportion needs at least one trial")
    p = x / n
    design_effect = 1.0
    if k > 1 and 0 < p < 1:
        # the pooled rate's variance from the seeds' scatter, against the binomial one (both unbiased,
        # so that seeds of one trial each, where the two are the same number, keep the binomial)
        between = k / (k - 1) * sum((xi - p * ni) ** 2 for xi, ni in zip(successes, trials)) / (n * n)
        binomial = p * (1 - p) / (n - 1)
        if between > binomial * (1 + 1e-9):  # beyond rounding
            design_effect = between / binomial
    z = Z95 if design_effect == 1.0 else t95(k - 1)
    low, high = wilson(x / design_effect, n / design_effect, z)
    return Interval(p, low, high, WILSON)


def positive(values: Sequence[float]) -> Interval:
    """Positive values, at least two -> the geometric mean with Student's t on the logarithm."""
    if min(values) <= 0:
        raise ValueError(f"t on the log needs positive values, got {min(values)}")
    mean, half = _t([math.log(v) for v in values])
    return Interval(math.exp(mean), math.exp(mean - half), math.exp(mean + half), LOG_T, len(set(values)) > 1)


def signed(values: Sequence[float]) -> Interval:
    """Values, at least two -> the mean with Student's t."""
    mean, half = _t(values)
    return Interval(mean, mean - half, mean + half, T, len(set(values)) > 1)


def _t(values: Sequence[float]) -> tuple[float, float]:
    n = len(values)
    if n < 2:
        raise ValueError("an interval over seeds needs at least two")
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, t95(n - 1) * std / math.sqrt(n)
