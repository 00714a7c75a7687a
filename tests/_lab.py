"""A made-up result folder for the lab-comparison tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

import condperc as cp


def model_folder(d: Path, params=None) -> Path:
    """Write a result folder as `condperc run --out DIR` does (summary.csv, runs.nc,
    params.toml) with made-up currents: run k is f(t) (1 + 0.3 q_k) with
    f = 1e-3 x^2 / (1 + x^2), x = max(t - 4, 0) / 3, and q symmetric about 0, so
    the ensemble mean is exactly f.  ``params``: the paper preset by default."""
    import xarray as xr

    t = np.arange(1.0, 14.0)
    x = np.maximum(t - 4.0, 0.0) / 3.0
    f = 1e-3 * x**2 / (1 + x**2)
    q = np.linspace(-1.5, 1.5, 11)
    runs = f[None, :] * (1 + 0.3 * q[:, None])
    xr.Dataset({"current_A": (("run", "t"), runs)},
               coords={"run": np.arange(11), "t": t}).to_netcdf(d / "runs.nc")
    pd.DataFrame({"t": t, "current_mean_A": runs.mean(0), "current_std_A": runs.std(0, ddof=1),
                  "runs": 11}).to_csv(d / "summary.csv", index=False)
    cp.save_params(cp.preset("paper") if params is None else params, d / "params.toml")
    return d
