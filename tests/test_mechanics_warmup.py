"""The kernel warm-up that ``make`` runs after installing (condperc/mechanics/_warmup.py).

It compiles the mechanics' numba kernels by etching small arrays; an
option of :class:`condperc.Params` with a mechanics path of its own that
it does not etch would be compiled by the first user etch instead.  (The
etches themselves run in every fresh set-up, CI's included.)
"""

from __future__ import annotations

import dataclasses

import condperc as cp
from condperc.mechanics import _warmup


def test_the_warm_up_etches_every_mechanics_choice():
    fields = {f.name: f for f in dataclasses.fields(cp.Params)}
    params = [p for p, _ in _warmup.etches()]
    for name in _warmup.MECHANICS_CHOICES:
        choices = set(fields[name].metadata["choices"])
        assert {getattr(p, name) for p in params} == choices, name
    # both contact models on every boundary, friction on the sliding one
    pairs = {(p.contact_model, p.boundary) for p in params}
    assert pairs == {(m, b) for m in fields["contact_model"].metadata["choices"]
                     for b in fields["boundary"].metadata["choices"]}
    assert any(p.contact_friction > 0 and p.contact_model == "sliding" for p in params)
    # and the bookkeeping of large arrays, forced on a small one
    large = [opts for _, opts in _warmup.etches() if opts is not None]
    assert large and all(o.adjacency_min == o.extract_min == o.member_lists_min == 0
                         for o in large)

