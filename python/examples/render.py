#!/usr/bin/env python3
"""Render a `psoc eval` trajectory to an MP4 with Gymnasium's MuJoCo renderer.

    psoc eval RUN_DIR --episodes 1 --out /tmp/ev
    python3 python/examples/render.py /tmp/ev/trajectory.json --out hopper.mp4 \
        [--episode 0] [--width 480] [--height 480] [--fps F] [--png frame.png [--png-frame K]]

trajectory.json holds, per episode, MuJoCo's generalised positions and velocities after the
reset and after every step (`qpos`, `qvel`: steps + 1 rows) and the control step `dt_s`. Each
row is put into a Gymnasium environment of the same name with `set_state` (which runs MuJoCo's
forward kinematics) and rendered: the frames show the states psoc's simulation went through,
not a re-simulation. The video plays in real time by default (fps = 1 / dt_s: 125 for
Hopper-v5, 20 for HalfCheetah-v5).

Offscreen rendering needs an OpenGL without a display: EGL (MUJOCO_GL=egl, the default here;
Debian's libegl1, libegl-mesa0 and libgl1-mesa-dri) or OSMesa (MUJOCO_GL=osmesa; libosmesa6).
Python packages: gymnasium[mujoco], imageio, imageio-ffmpeg (docs/training.md).
"""

import argparse
import json
import os
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trajectory", help="trajectory.json written by `psoc eval`")
    ap.add_argument("--out", required=True, help="the MP4 file to write")
    ap.add_argument("--episode", type=int, default=0, help="episode index (default 0)")
    ap.add_argument("--width", type=int, default=480, help="frame width, pixels (default 480)")
    ap.add_argument("--height", type=int, default=480, help="frame height, pixels (default 480)")
    ap.add_argument("--fps", type=float, default=None, help="frames per second (default 1 / dt_s)")
    ap.add_argument("--png", default=None, help="also save one frame as a PNG here")
    ap.add_argument("--png-frame", type=int, default=None, help="the frame --png saves (default the middle one)")
    a = ap.parse_args()

    # The GL back end is chosen when mujoco is imported: set it first.
    os.environ.setdefault("MUJOCO_GL", "egl")
    import gymnasium as gym
    import imageio.v2 as imageio
    import numpy as np

    with open(a.trajectory) as f:
        traj = json.load(f)
    episodes = traj.get("episodes", [])
    if not 0 <= a.episode < len(episodes):
        print(f"{a.trajectory}: --episode {a.episode}: the file has {len(episodes)} episodes", file=sys.stderr)
        return 2
    ep = episodes[a.episode]
    qpos, qvel = ep.get("qpos"), ep.get("qvel")
    if not qpos or not qvel or len(qpos) != len(qvel):
        print(f"{a.trajectory}: episode {a.episode} has no qpos/qvel rows of equal length "
              f"(only the MuJoCo tasks, Hopper-v5 and HalfCheetah-v5, have them)", file=sys.stderr)
        return 2
    env = gym.make(traj["env"], render_mode="rgb_array", width=a.width, height=a.height)
    env.reset(seed=int(ep.get("seed", 0)))
    sim = env.unwrapped
    if sim.model.nq != len(qpos[0]) or sim.model.nv != len(qvel[0]):
        print(f"{a.trajectory}: rows of {len(qpos[0])} qpos and {len(qvel[0])} qvel, but Gymnasium's "
              f"{traj['env']} has nq = {sim.model.nq}, nv = {sim.model.nv}", file=sys.stderr)
        return 2
    frames = []
    for p, v in zip(qpos, qvel):
        sim.set_state(np.asarray(p, dtype=np.float64), np.asarray(v, dtype=np.float64))
        frames.append(env.render())
    env.close()
    fps = a.fps if a.fps else 1.0 / float(traj["dt_s"])
    # macro_block_size 1: any width and height, not only multiples of 16.
    imageio.mimwrite(a.out, frames, fps=fps, codec="libx264", macro_block_size=1)
    print(f"{a.out}: {len(frames)} frames of {a.width}×{a.height} at {fps:g} fps "
          f"(episode {a.episode}, return {ep.get('return_sum', float('nan')):.1f}, {ep.get('steps')} steps)")
    if a.png:
        k = len(frames) // 2 if a.png_frame is None else a.png_frame
        if not 0 <= k < len(frames):
            print(f"--png-frame {k}: the video has {len(frames)} frames", file=sys.stderr)
            return 2
        imageio.imwrite(a.png, frames[k])
        print(f"{a.png}: frame {k}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
