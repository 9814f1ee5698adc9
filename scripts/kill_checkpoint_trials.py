"""Kill -9 a checkpoint writer at random moments, N trials (default 50), and print a tally.

    python scripts/kill_checkpoint_trials.py [TRIALS] [SEED]

Each trial: a subprocess saves checkpoints k = 0, 1, ... (content derived from k); it is
SIGKILLed after a random delay; load_checkpoint must return a complete, checksum-valid
checkpoint matching its step, no older than the last save that returned before the kill.
"""

import collections
import os
import random
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests"))
from ckpt_kill import run_trial  # noqa: E402


def main() -> int:
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 12345)
    tally = collections.Counter()
    t0 = time.time()
    for i in range(trials):
        with tempfile.TemporaryDirectory() as d:
            try:
                r = run_trial(os.path.join(d, "checkpoints"), rng)
            except AssertionError as e:
                tally["FAILED"] += 1
                print(f"trial {i}: FAILED {e}")
                continue
        if r["loaded"] is None:
            tally["killed before the first save (no checkpoint, StoreError)"] += 1
        elif r["last"] is None:
            tally["first save committed but not reported"] += 1
        elif r["loaded"] == r["last"]:
            tally["loaded the last reported save"] += 1
        else:
            tally["loaded the save in flight (committed just before the kill)"] += 1
        print(f"trial {i}: delay {r['delay']:.3f}s last reported {r['last']} loaded {r['loaded']}")
    print(f"\n{trials} trials in {time.time() - t0:.1f}s")
    for k, v in sorted(tally.items()):
        print(f"  {v:4d}  {k}")
    return 1 if tally["FAILED"] else 0


if __name__ == "__main__":
    sys.exit(main())
