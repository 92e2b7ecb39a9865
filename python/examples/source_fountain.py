#!/usr/bin/env python3
"""A fountain from Python: a scene built as a dict with a source FAB, run to disk with a
progress bar, then stepped in memory and read as NumPy arrays.

    PYTHONPATH=build/python python3 python/examples/source_fountain.py [OUT] [--plot]

OUT defaults to out/py_fountain (replaced when it exists). --plot saves OUT/particles.png with
matplotlib when that is installed.
"""
import pathlib
import sys

import numpy as np

import fabsim

SCENE = {
    "version": 1,
    "description": "A nozzle FAB shoots water up and sideways into a basin FAB that drains it.",
    "domain": {"min": [0, 0, 0], "max": [2, 1, 1.25], "voxel_size": 0.0625},
    "time": {"fps": 24, "frames": 24},
    "fabs": [
        {"name": "nozzle",
         "shape": {"type": "box", "min": [0.2, 0.42, 0.0], "max": [0.36, 0.58, 0.2]},
         "material": {"type": "constant", "velocity": [2.2, 0, 2.5]}},
        {"name": "basin",
         "shape": {"type": "box", "min": [1.2, 0.2, -0.5], "max": [1.9, 0.8, 0.15]},
         "material": {"type": "constant", "velocity": [0, 0, -1]}},
    ],
}


def progress_bar(p):
    width = 30
    filled = int(p["done"] * width)
    eta = "--" if p["eta_seconds"] is None else f"{p['eta_seconds']:.0f} s"
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] frame {p['frame']}/{p['last_frame']} "
          f"substep {p['substep']}  {p['particles']} particles  ETA {eta}  ", end="", file=sys.stderr)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    out = pathlib.Path(args[0] if args else "out/py_fountain")
    scene = fabsim.Scene.from_dict(SCENE)
    print(scene, "-", scene.validate()["summary"])

    # 1. The whole run to disk, as `fabsim run` does (Ctrl-C stops after the frame in progress).
    summary = fabsim.run(scene, out, overwrite=True, progress=progress_bar)
    print(f"\n{summary['status']}: {summary['frames_written']} frames, {summary['particles']} particles, "
          f"{summary['wall_seconds']:.1f} s -> {summary['output_dir']}")

    # 2. The same scene stepped in memory, the particles read without copying (positions are copied).
    sim = fabsim.Simulation(scene)
    for _ in range(12):
        stats = sim.advance_frame()
    x, v, fab = sim.positions(), sim.velocities(), sim.source_fab()
    names = scene.fab_names
    print(f"t = {sim.time:.3f} s: {len(sim)} particles, liquid volume {stats['liquid_volume']:.4f} m^3")
    for f, name in enumerate(names):
        mine = fab == f
        print(f"  from {name}: {mine.sum()} particles, mean speed {np.linalg.norm(v[mine], axis=1).mean():.2f} m/s"
              if mine.any() else f"  from {name}: none")
        print(f"    sourced {stats['fabs'][f]['sourced_volume']:.4f} m^3, sunk {stats['fabs'][f]['sunk_volume']:.4f} m^3 "
              "this frame")
    print(f"  highest particle at z = {x[:, 2].max():.3f} m")

    if "--plot" in sys.argv:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed; no plot")
            return
        fig, ax = plt.subplots(figsize=(8, 5))
        ax.scatter(x[:, 0], x[:, 2], s=1, c=np.linalg.norm(v, axis=1), cmap="viridis")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_aspect("equal")
        fig.savefig(out / "particles.png", dpi=120)
        print(f"  plot: {out / 'particles.png'}")


if __name__ == "__main__":
    main()
