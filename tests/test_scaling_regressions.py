"""Regressions of the fits, each found by running the pipeline."""

import numpy as np

from condperc import IllPosedFitError
from condperc.scaling import fit_onset


def test_onset_fit_of_a_step_does_not_divide_by_zero():
    # P jumps to a constant (3 runs of a small free array: 0, then 1/3 for ever).
    # The log-linear start has exponent ~ -1e-16; 0**x at t_c raised RuntimeWarning
    # (an error in this suite) instead of a fit or IllPosedFitError.
    t = np.arange(1.0, 31.0)
    P = np.where(t >= 11, 1 / 3, 0.0)
    try:
        fit = fit_onset(t, P)
    except IllPosedFitError:
        return
    assert 10 <= fit.t_c <= 11
    assert abs(fit.exponent) < 0.05  # a step is a power law of exponent 0
    np.testing.assert_allclose(fit(t[t > 11]), 1 / 3, rtol=0.05)
