"""Peak memory and time of one large etch run and of its G(t).

    python benchmarks/memory.py --size 100          # the mechanics and G(t) of one run
    python benchmarks/memory.py --circuit-only 1000  # G(t) of a 1000 x 1000 random history
    python benchmarks/memory.py --size 1000 --circuit-only --progress  # the 10^6-wire etch
    python benchmarks/memory.py --size 1000 --circuit-only --progress --checkpoint ckpt
        # the same, resumable: run it again after an interruption

Each measurement runs in a fresh subprocess so that its peak resident set
size (``ru_maxrss``) is its own.  The circuit-only mode uses a random bond
history whose bonds form uniformly over the etch (``circuit._bonds``), the
cheap stand-in for a 1000 x 1000 etch run (an etch of that size takes hours:
BENCHMARKS.md, memory and scale).  ``--progress`` shows the etch's progress
bar (on standard error).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
import numpy as np
import condperc as cp
from condperc.circuit import conductance_history
mode, size, progress = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
save, ckpt = sys.argv[4] or None, sys.argv[5] or None
times = np.arange(1.0, 14.0)
out = {}
if ckpt is not None:  # how far an earlier, interrupted segment got
    import os
    if os.path.exists(ckpt):
        with np.load(ckpt, allow_pickle=False) as z:
            out["resumed_at_step"] = int(z["done"])
t0 = time.perf_counter()
if mode == "etch":
    run = cp.simulate_etch(cp.preset("paper", rows=size, cols=size), rng=1, progress=progress,
                           checkpoint=ckpt)
    out["mechanics_s"] = time.perf_counter() - t0
    out["contacts"] = len(run.contacts)
    hist = run
else:
    from condperc.circuit._bonds import uniform_bond_history
    hist = uniform_bond_history(size, size, rng=1, t_scale=13.0)
    out["contacts"] = len(hist.contacts)
t1 = time.perf_counter()
g = conductance_history(hist, times=times,
                        params=cp.preset("paper", rows=size, cols=size)).conductance
out["conductance_s"] = time.perf_counter() - t1
out["G_last_S"] = float(g[-1])
out["peak_rss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
if mode == "etch":  # what the array did (after the peak was read)
    from condperc.percolation import history_stats
    st = history_stats(run, [13.0])
    out.update(p_contact_13=float(st.p_contact[0]), largest_13=int(st.largest[0]),
               spans_13=bool(st.spans[0]), first_contact=float(run.contacts.t_on[0]))
    if save:
        run.save(save)
print(json.dumps(out))
"""


def measure(mode: str, size: int, progress: bool = False, save: str | None = None,
            checkpoint: str | None = None) -> dict:
    res = subprocess.run([sys.executable, "-c", CHILD, mode, str(size), str(int(progress)),
                          save or "", checkpoint or ""],
                         stdout=subprocess.PIPE, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, nargs="*", default=[50, 100])
    ap.add_argument("--circuit-only", type=int, nargs="*", default=[1000])
    ap.add_argument("--progress", action="store_true", help="show the etch progress bar")
    ap.add_argument("--save", metavar="DIR", help="write each etch run to DIR/etch-SIZE.npz")
    ap.add_argument("--checkpoint", metavar="DIR",
                    help="checkpoint each etch to DIR/etch-SIZE.ckpt.npz every 10 minutes; "
                         "run the same command again to resume an interrupted one")
    args = ap.parse_args(argv)
    for folder in (args.save, args.checkpoint):  # before hours of etch, not after
        if folder:
            Path(folder).mkdir(parents=True, exist_ok=True)
    for size in args.size:
        save = f"{args.save}/etch-{size}.npz" if args.save else None
        ckpt = f"{args.checkpoint}/etch-{size}.ckpt.npz" if args.checkpoint else None
        print(f"etch {size}x{size}:", measure("etch", size, args.progress, save, ckpt),
              flush=True)
    for size in args.circuit_only:
        print(f"G(t) of a random {size}x{size} history:", measure("random", size), flush=True)


if __name__ == "__main__":
    main()
