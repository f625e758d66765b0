"""One-sided tests "rule R' beats the rest of its parent R" on shared-reward evidence.

All records of one cycle (the ticks of a step cycle, the neurons of a tick) share one
reward, so they are not independent. The tests here count evidence at the level of
cycles: the difference of the record-weighted means of the two groups (R' and R minus R')
gets a *cluster-robust* (sandwich) variance with cycles as clusters, and the degrees of
freedom / effective sample sizes are those of cycles, not records. When every cycle holds a
single record this reduces to the usual two-sample tests:

* ``"welch"``: Welch's t on the rewards;
* ``"mannwhitney"`` (default): the same t computed on the mid-ranks of the rewards, the
  rank-transform form of the Mann-Whitney/Wilcoxon test (Conover & Iman 1981), robust to
  skewed rewards;
* ``"fisher"``: rewards binarized (``r > threshold``), right-tailed Fisher exact test on
  counts deflated by the design effect of each group (Rao & Scott), as in the reference
  implementations of SPI with binary outcomes.

Everything is vectorized over candidate rules: a group is a 0/1 mask over *cells* (distinct
(neuron, inputs, output) combinations). The per-cycle sums needed by the sandwich come from
cell x cell Gram matrices (:func:`compare_groups`) or from any other source of the same sums
(:func:`compare_sums`; the SPI search takes them from cycle patterns, see
:mod:`.statistics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy import stats

from multiped_lite.limits import check_choice

__all__ = ["TESTS", "GroupComparison", "compare_groups", "compare_sums"]

TESTS = ("mannwhitney", "welch", "fisher")
ALTERNATIVES = ("greater", "less")


@dataclass
class GroupComparison:
    """Vectorized result of comparing group 1 (R') with group 0 (R minus R')."""

    n1: np.ndarray  # records
    n0: np.ndarray
    eff1: np.ndarray  # effective number of independent cycles
    eff0: np.ndarray
    mean1: np.ndarray  # mean of the test values (ranks, rewards or 0/1)
    mean0: np.ndarray
    stat: np.ndarray  # t statistic (nan where not computable)
    p_value: np.ndarray  # one-sided, H1: group 1 > group 0 (``alternative="less"``: <)


def mask_product(K: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``K @ G`` for a 0/1 mask matrix K, avoiding multithreaded BLAS on large products
    (OpenBLAS threads thrash on a loaded machine; scipy.sparse products are serial)."""
    if K.size * G.shape[-1] <= 100_000:
        return K @ G
    return np.asarray(sp.csr_matrix(K) @ G)


def compare_groups(
    K1: np.ndarray,
    K0: np.ndarray,
    cnt: np.ndarray,
    sum_v: np.ndarray,
    G_vv: np.ndarray,
    G_vn: np.ndarray,
    G_nn: np.ndarray,
    test: str = "mannwhitney",
    shift: float = 0.0,
    rows: np.ndarray | None = None,
    alternative: str = "greater",
) -> GroupComparison:
    """Compare two groups of records given as cell masks ``K1``, ``K0`` (m x cells).

    ``cnt``/``sum_v``: per cell record count and sum of (centered) test values;
    ``G_xy[a, b] = Σ_c x_a(c) y_b(c)`` over cycles c, where n_a(c) counts the records of cell
    a in cycle c and v_a(c) sums their values (diagonal Gram matrices = independent records).
    ``shift`` is the value added back to means (the centering constant, used by Fisher).
    ``rows``: compute p-values only for these rows (others get p = 1). ``alternative``:
    ``"greater"`` (H1: group 1 earns more) or ``"less"`` (an exception, see SPISearch).
    """
    check_choice(test, "test", TESTS)
    n1, n0 = K1 @ cnt, K0 @ cnt
    S1nn, S1vv, S1vn = (mask_product(K1, G) for G in (G_nn, G_vv, G_vn))
    S0nn, S0vn = mask_product(K0, G_nn), mask_product(K0, G_vn)

    def rd(A, B):
        return np.einsum("ij,ij->i", A, B)

    q = (rd(S1nn, K1), rd(S0nn, K0), rd(S1nn, K0))
    # G_vn[a, b] = Σ_c v_a n_b: Σ_c s1 n1, Σ_c s0 n0, Σ_c s1 n0, Σ_c s0 n1
    b = (rd(S1vn, K1), rd(S0vn, K0), rd(S1vn, K0), rd(S0vn, K1))
    a = (rd(S1vv, K1), rd(mask_product(K0, G_vv), K0), rd(S1vv, K0))
    return compare_sums(n1, n0, K1 @ sum_v, K0 @ sum_v, q, b, a, test, shift, rows, alternative)


def compare_sums(
    n1: np.ndarray,
    n0: np.ndarray,
    s1: np.ndarray,
    s0: np.ndarray,
    q: tuple,
    b: tuple,
    a: tuple,
    test: str = "mannwhitney",
    shift: float = 0.0,
    rows: np.ndarray | None = None,
    alternative: str = "greater",
) -> GroupComparison:
    """The tests of :func:`compare_groups` from the per-cycle sums of the two groups.

    With n_g(c) the records of group g in cycle c and s_g(c) the sum of their (centered)
    test values: ``n1, n0`` records and ``s1, s0`` value sums of each group;
    ``q = (Σ_c n1², Σ_c n0², Σ_c n1 n0)``, ``b = (Σ_c s1 n1, Σ_c s0 n0, Σ_c s1 n0,
    Σ_c s0 n1)``, ``a = (Σ_c s1², Σ_c s0², Σ_c s1 s0)``; arrays over the compared rows.
    """
    check_choice(test, "test", TESTS)
    check_choice(alternative, "alternative", ALTERNATIVES)
    sign = 1.0 if alternative == "greater" else -1.0
    q11, q00, q10 = q
    b11, b00, b10, b01 = b
    a11, a00, a10 = a
    with np.errstate(divide="ignore", invalid="ignore"):
        m1, m0 = s1 / n1, s0 / n0
        eff1, eff0 = n1**2 / q11, n0**2 / q00
        uu1 = a11 - 2 * m1 * b11 + m1**2 * q11
        uu0 = a00 - 2 * m0 * b00 + m0**2 * q00
        uu10 = a10 - m0 * b10 - m1 * b01 + m1 * m0 * q10
        c1 = eff1 / (eff1 - 1)  # small-sample correction, as n/(n-1) for a variance
        c0 = eff0 / (eff0 - 1)
        v1 = np.maximum(uu1, 0) / n1**2 * c1
        v0 = np.maximum(uu0, 0) / n0**2 * c0
        var = np.maximum(v1 + v0 - 2 * uu10 / (n1 * n0), 0.0)
        t = (m1 - m0) / np.sqrt(var)
    ok = (n1 > 0) & (n0 > 0) & (eff1 > 1) & (eff0 > 1)
    if rows is not None:
        sel = np.zeros_like(ok)
        sel[rows] = True
        ok &= sel
    p = np.ones(len(n1))
    if test == "fisher":
        for k in np.flatnonzero(ok):
            # design effect from the plain sandwich (= 1 exactly for independent records)
            raw1, raw0 = max(uu1[k], 0) / n1[k] ** 2, max(uu0[k], 0) / n0[k] ** 2
            p[k] = _fisher_rao_scott(
                n1[k], n0[k], m1[k] + shift, m0[k] + shift, raw1, raw0, alternative
            )
    else:
        dof = np.maximum(np.minimum(eff1, eff0) - 1, 1.0)
        # groups that never differ (e.g. modules acting together with shared rewards) give
        # a zero variance up to rounding: decide those by the sign of a non-trivial gap
        zero = ok & (var <= 1e-24)
        live = ok & ~zero
        p[live] = stats.t.sf(sign * t[live], dof[live])
        p[zero] = np.where(sign * (m1[zero] - m0[zero]) > 1e-9, 0.0, 1.0)
    return GroupComparison(n1, n0, eff1, eff0, m1 + shift, m0 + shift, t, p)


def _fisher_rao_scott(n1, n0, p1, p0, v1, v0, alternative="greater") -> float:
    """One-tailed Fisher exact test on design-effect deflated counts (right-tailed unless
    ``alternative="less"``)."""

    def effective(n, p, v):
        naive = p * (1 - p) / n
        deff = max(1.0, v / naive) if naive > 0 else 1.0
        ne = n / deff
        a = int(round(p * ne))
        return a, max(int(round(ne)) - a, 0)

    a1, b1 = effective(n1, p1, v1)
    a0, b0 = effective(n0, p0, v0)
    if a1 + b1 == 0 or a0 + b0 == 0:
        return 1.0
    return float(stats.fisher_exact([[a1, b1], [a0, b0]], alternative=alternative)[1])
