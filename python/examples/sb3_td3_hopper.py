#!/usr/bin/env python3
"""Train Stable-Baselines3 TD3 (or DDPG) on Gymnasium's Hopper-v5 with dropout masks from
psoc's simulated pcmos-sa1100 coprocessor at keep 0.8 on the actor's input, acting path only,
logging each episode's return and mask energy (docs/python.md).

The default is a short demonstration (2,000 steps, about a minute on one core); a run that
learns needs about a million:

    python3 python/examples/sb3_td3_hopper.py                          # short default
    python3 python/examples/sb3_td3_hopper.py --steps 1000000 --seed 2 --keep 0.9 \\
        --hw hw-models/pcmos-modern.json --out runs/sb3-td3-hopper     # a long run
    python3 python/examples/sb3_td3_hopper.py --masks ideal            # ideal masks instead

Writes OUT/episodes.csv (episode, timesteps, return, length, mask_bits, mask_energy_j,
total_mask_energy_j) and OUT/summary.json, and prints one line per episode.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", choices=["td3", "ddpg"], default="td3", help="SB3 algorithm (default td3)")
    ap.add_argument("--steps", type=int, default=2000, help="environment steps (default 2000; ~1e6 to learn)")
    ap.add_argument("--seed", type=int, default=1, help="seed of SB3, the environment and the masks (default 1)")
    ap.add_argument("--keep", type=float, default=0.8, help="keep probability of the masks (default 0.8)")
    ap.add_argument(
        "--hw",
        default=str(REPO / "hw-models" / "pcmos-sa1100.json"),
        help="hardware parameter file whose coprocessor makes the masks (default hw-models/pcmos-sa1100.json)",
    )
    ap.add_argument("--masks", choices=["hw", "ideal"], default="hw", help="hw (the --hw coprocessor) or ideal masks")
    ap.add_argument("--per-episode", action="store_true", help="one mask per episode instead of one per step")
    ap.add_argument("--learning-starts", type=int, default=None, help="random steps before learning (default min(1000, steps/2))")
    ap.add_argument("--net", default="256,256", help="hidden sizes of actor and critics (default 256,256)")
    ap.add_argument("--out", default="out/sb3-td3-hopper", help="output folder (default out/sb3-td3-hopper)")
    a = ap.parse_args(argv)

    import gymnasium as gym
    import torch
    from stable_baselines3 import DDPG, TD3
    from stable_baselines3.common.monitor import Monitor

    from psoc.sb3 import HwDropoutTD3Policy, MaskEnergyLogger

    if a.steps < 1:
        ap.error(f"--steps: value {a.steps} is out of range; valid: [1, 2^31]")
    torch.set_num_threads(1)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    source = "ideal" if a.masks == "ideal" else f"hw:{a.hw}"
    env = Monitor(gym.make("Hopper-v5"))
    algo = TD3 if a.algo == "td3" else DDPG
    learning_starts = a.learning_starts if a.learning_starts is not None else min(1000, a.steps // 2)
    model = algo(
        HwDropoutTD3Policy,
        env,
        seed=a.seed,
        learning_starts=learning_starts,
        verbose=0,
        device="cpu",
        policy_kwargs=dict(
            net_arch=[int(x) for x in a.net.split(",")],
            mask_source=source,
            keep=a.keep,
            mask_seed=a.seed,
            per_episode=a.per_episode,
        ),
    )
    layer = model.policy.hw_dropout
    print(f"{a.algo.upper()} on Hopper-v5, {a.steps} steps, seed {a.seed}; masks {layer.source!r}", file=sys.stderr)
    t0 = time.perf_counter()
    with open(out / "episodes.csv", "w", newline="") as f:
        logger = MaskEnergyLogger(csv_file=f)
        model.learn(total_timesteps=a.steps, callback=logger)
    wall = time.perf_counter() - t0
    led = layer.ledger()
    summary = {
        "algo": a.algo,
        "env": "Hopper-v5",
        "steps": a.steps,
        "seed": a.seed,
        "keep": a.keep,
        "masks": source,
        "keep_p_of_source": layer.source.keep_p,
        "per_episode": a.per_episode,
        "episodes": len(logger.rows),
        "last_return": logger.rows[-1]["return"] if logger.rows else None,
        "acting_calls": layer.acting_calls,
        "learning_calls": layer.learning_calls,
        "mask_bits": layer.bits_drawn,
        "mask_energy_j": layer.energy_j(),
        "mask_energy_per_bit_j": layer.energy_j() / layer.bits_drawn if layer.bits_drawn else None,
        "ledger": led,
        "wall_s": wall,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(
        f"done: {len(logger.rows)} episodes, {layer.bits_drawn} mask bits, {layer.energy_j():.4e} J of masks, "
        f"{wall:.1f} s; {out / 'episodes.csv'}, {out / 'summary.json'}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
