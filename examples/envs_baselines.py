"""Compare the RBTS supervisor with random policies in swarmdes/SwarmRecovery-v0.

    PYTHONPATH=src python examples/envs_baselines.py --episodes 1000 --backend kinematic

Needs the ``envs`` extra (pip install 'swarmdes[envs]'); docs/envs.md explains the table.
Prints the table, then the CPU time each policy took.
"""

from __future__ import annotations

import argparse
import time

from swarmdes.envs.baselines import POLICIES, BaselineResult, run_baselines
from swarmdes.envs.world import BACKENDS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=200)
    parser.add_argument("--backend", choices=BACKENDS, default="kinematic")
    args = parser.parse_args()
    rows = []
    seconds = []
    for policy in POLICIES:
        t0 = time.process_time()
        part = run_baselines(args.episodes, args.seed, args.max_steps, (policy,), args.backend)
        seconds.append(time.process_time() - t0)
        rows.extend(part.rows)
    result = BaselineResult(args.episodes, args.seed, args.max_steps, tuple(rows), args.backend)
    print(result.to_text())
    each = ", ".join(f"{p} {s:.1f} s" for p, s in zip(POLICIES, seconds, strict=True))
    print(f"CPU time: {each} (total {sum(seconds):.1f} s)")


if __name__ == "__main__":
    main()
