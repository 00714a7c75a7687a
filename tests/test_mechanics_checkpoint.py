"""An etch interrupted and resumed from its checkpoint gives the uninterrupted history."""

from __future__ import annotations

import json

import numpy as np
import pytest

import condperc as cp
from condperc.mechanics import MechanicsOptions, _run

PARAMS = cp.preset("paper", rows=10, cols=10, t_max=9.0)


class Interrupted(Exception):
    pass


def _interrupt_after(monkeypatch, steps: int):
    """Make the etch stop (as a killed process would) after ``steps`` etch steps."""
    original = _run._advance
    calls = {"n": 0}

    def advance(*args, **kwargs):
        if calls["n"] == steps:
            raise Interrupted
        calls["n"] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(_run, "_advance", advance)


def _checkpoint_at(monkeypatch, path, steps: int, **kwargs) -> None:
    """Etch ``PARAMS`` with seed 4 until it is stopped after ``steps`` steps, leaving ``path``."""
    with monkeypatch.context() as mp:
        _interrupt_after(mp, steps)
        with pytest.raises(Interrupted):
            cp.simulate_etch(PARAMS, rng=4, checkpoint=path, checkpoint_interval=0.0,
                             **kwargs)


def _same(a: cp.EtchRun, b: cp.EtchRun) -> None:
    for name in ("i", "j", "t_on"):
        np.testing.assert_array_equal(getattr(a.contacts, name), getattr(b.contacts, name))
    for name in ("displacements", "residual", "min_gap", "iterations", "converged",
                 "length_factors", "times"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("large", [False, True])  # label scans / member lists and parts
def test_resumed_etch_is_bit_identical(tmp_path, monkeypatch, large):
    # large: the bookkeeping of arrays of 4096 wires and more, on 10 x 10
    options = (MechanicsOptions(extract_min=0, member_lists_min=0, adjacency_min=0)
               if large else None)
    whole = cp.simulate_etch(PARAMS, rng=4, options=options)
    path = tmp_path / "etch.ckpt.npz"
    # stop in the middle of the clumping (t = 6.5: steps 130 of 180)
    _checkpoint_at(monkeypatch, path, 130, options=options)
    assert path.exists()
    with np.load(path, allow_pickle=False) as z:
        assert int(z["done"]) == 130 and len(z["contact_i"]) > 0
    original, calls = _run._advance, []
    monkeypatch.setattr(_run, "_advance", lambda *a, **k: calls.append(1) or original(*a, **k))
    resumed = cp.simulate_etch(PARAMS, rng=4, options=options, checkpoint=path,
                               checkpoint_interval=0.0)
    assert len(calls) == 180 - 130  # it went on from the checkpoint
    _same(whole, resumed)
    assert not path.exists()  # removed once the etch is complete
    assert not list(tmp_path.iterdir())  # and no temporary file left


def test_a_checkpoint_of_another_etch_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "etch.ckpt.npz"
    _checkpoint_at(monkeypatch, path, 100)
    before = path.read_bytes()
    with pytest.raises(cp.CondpercError, match="another etch"):
        cp.simulate_etch(PARAMS, rng=5, checkpoint=path)  # other length factors
    with pytest.raises(cp.CondpercError, match="another etch"):
        cp.simulate_etch(PARAMS.replace(hamaker=2e-20), rng=4, checkpoint=path)
    with pytest.raises(cp.CondpercError, match="another etch"):  # other solver options
        cp.simulate_etch(PARAMS, rng=4, checkpoint=path,
                         options=MechanicsOptions(sliding_trust=0.25))
    assert path.read_bytes() == before  # left as it was
    path.write_bytes(b"not a zip")
    with pytest.raises(cp.CondpercError, match="not a readable etch checkpoint"):
        cp.simulate_etch(PARAMS, rng=4, checkpoint=path)


def test_a_checkpoint_from_before_the_damping_bound_resumes_only_without_it(tmp_path,
                                                                            monkeypatch):
    # a checkpoint whose options lack sliding_bound_start was written by the
    # solver without the bound: an etch with the default bound is another etch,
    # one with sliding_bound_start = 0 resumes it and gives its uninterrupted history
    off = MechanicsOptions(sliding_bound_start=0.0)
    path = tmp_path / "etch.ckpt.npz"
    _checkpoint_at(monkeypatch, path, 130, options=off)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    fields = json.loads(str(arrays["options_json"]))
    del fields["sliding_bound_start"]
    arrays["options_json"] = np.array(json.dumps(fields, sort_keys=True))
    np.savez(path, **arrays)
    with pytest.raises(cp.CondpercError, match="another etch"):
        cp.simulate_etch(PARAMS, rng=4, checkpoint=path)
    resumed = cp.simulate_etch(PARAMS, rng=4, options=off, checkpoint=path)
    _same(cp.simulate_etch(PARAMS, rng=4, options=off), resumed)


def test_ctrl_c_in_a_step_checkpoints_the_last_completed_one(tmp_path, monkeypatch):
    # Ctrl-C while step 131 relaxes (the tips, bundles, log and generator already
    # changed in place): the checkpoint holds the 130 steps before it, and the
    # resumed etch is the uninterrupted one, bit for bit
    whole = cp.simulate_etch(PARAMS, rng=4)
    path = tmp_path / "etch.ckpt.npz"
    original, calls = _run._advance, {"n": 0}

    def advance(*args, **kwargs):
        info = original(*args, **kwargs)
        calls["n"] += 1
        if calls["n"] == 131:
            raise KeyboardInterrupt
        return info

    with monkeypatch.context() as mp:
        mp.setattr(_run, "_advance", advance)
        with pytest.raises(KeyboardInterrupt):
            # no checkpoint falls due by time: the one written is Ctrl-C's
            cp.simulate_etch(PARAMS, rng=4, checkpoint=path, checkpoint_interval=1e9)
    with np.load(path, allow_pickle=False) as z:
        assert int(z["done"]) == 130
    _same(whole, cp.simulate_etch(PARAMS, rng=4, checkpoint=path, checkpoint_interval=1e9))
    assert not path.exists()


def test_failed_relaxation_leaves_the_state_before_its_step(tmp_path):
    # a budget of 4 iterations: the quiet steps converge in 1-3 (Newton on a
    # smooth path), the first snap (t = 5.25 for this seed) does not
    options = MechanicsOptions(max_iterations=4, iterations_per_wire=0)
    params = cp.preset("paper", rows=6, cols=6, t_max=8)
    path = tmp_path / "etch.npz"
    with pytest.raises(cp.ConvergenceError, match=r"saved in .*etch\.npz") as first:
        cp.simulate_etch(params, rng=1, options=options, checkpoint=path)
    assert path.exists()
    # resuming from the file repeats the failing step exactly
    with pytest.raises(cp.ConvergenceError) as again:
        cp.simulate_etch(params, rng=1, options=options, checkpoint=path)
    assert str(again.value) == str(first.value)
    assert "etch time 5.25" in str(first.value)


def test_run_one_names_the_run_that_failed():
    from condperc.experiment import run_one

    options = MechanicsOptions(max_iterations=4, iterations_per_wire=0)
    with pytest.raises(cp.ConvergenceError, match=r"^run 3: relaxation: no equilibrium"):
        run_one(cp.preset("paper", rows=6, cols=6, t_max=8), k=3, rng=1,
                mechanics_options=options)
