#!/usr/bin/env python3
"""How the ride figures of the main job's road runs converge with the road time (not a test).

Runs the built main job (target/release/halfcar, paper vehicle, every loop) over the ISO 8608
class C road at 60 km/h for figures over T = 5, 10, 20, 30, 40, 80 s after the 2 s warm-up and over a
long reference run (320 s), for seeds 1 .. 5, and prints per loop and T the largest deviation of
a_w centre and a_w seat (comfort), and of the front and rear dynamic tyre load ratios (road
holding), from the reference of the same seed, the worst over the seeds, in percent. Every run of
one seed drives the same road (`--road-length` of the reference run), a run of T seconds its first T
seconds: the deviation is that of the running figure from its long-run value.

    python3 bench/road_convergence.py [--times 5,10,20,30,40,80] [--reference 320] [--seeds 1,2,3,4,5]

docs/RIDE.md ("How long a run must be") holds its output.
"""
import argparse
import json
import pathlib
import subprocess
import tempfile

REPO = pathlib.Path(__file__).resolve().parent.parent
BINARY = REPO / "target" / "release" / "halfcar"
GROUPS = {"comfort (a_w centre, a_w seat)": ["a_w_centre", "a_w_seat"],
          "road holding (tyre load ratio front, rear)": ["tyre_load_ratio_front", "tyre_load_ratio_rear"]}
SPEED = 60 / 3.6
WARMUP = 2.0


def road_runs(args, duration: float, seed: int, out: pathlib.Path) -> dict:
    subprocess.run([args.binary, "--fmu-dir", args.fmu_dir, "--vehicle", "paper", "--no-plots", "--end", "0.5", "--jobs", "1",
                    "--road-classes", "C", "--road-time", repr(duration), "--road-seed", str(seed),
                    "--road-length", repr(args.length),
                    "--out", str(out)], cwd=REPO, check=False, capture_output=True, text=True)
    runs = json.loads((out / "roads.json").read_text())["runs"]
    return {r["run"]: r for r in runs}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--times", default="5,10,20,30,40,80")
    parser.add_argument("--reference", type=float, default=320.0)
    parser.add_argument("--seeds", default="1,2,3,4,5")
    parser.add_argument("--binary", default=str(BINARY))
    parser.add_argument("--fmu-dir", default=str(REPO / "fmu"))
    args = parser.parse_args()
    # One road per seed for every T: the length of the reference run's (60 km/h), so that a run of
    # T seconds drives the first T seconds of the reference's road.
    args.length = SPEED * (WARMUP + args.reference)
    times = [float(t) for t in args.times.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    worst = {}   # (group, run, T) -> worst deviation over the seeds and the group's figures
    growth = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            reference = road_runs(args, args.reference, seed, pathlib.Path(tmp) / f"ref{seed}")
            for name, row in reference.items():
                growth[name] = max(growth.get(name, 0.0), row.get("growth") or float("inf"))
            for t in times:
                runs = road_runs(args, t, seed, pathlib.Path(tmp) / f"{seed}_{t}")
                for name, row in runs.items():
                    ref = reference.get(name, {})
                    for group, figures in GROUPS.items():
                        deviations = [abs(row[f] / ref[f] - 1) for f in figures if row.get(f) is not None and ref.get(f)]
                        value = max(deviations) if deviations else float("inf")
                        worst[(group, name, t)] = max(worst.get((group, name, t), 0.0), value)
    names = list(dict.fromkeys(n for _, n, _ in worst))
    for group in GROUPS:
        header = ["run"] + [f"T = {t:g} s" for t in times] + [f"RMS growth at {args.reference:g} s"]
        print(f"\n{group}: largest deviation from the {args.reference:g} s run, worst of seeds "
              f"{', '.join(map(str, seeds))} (class C, 60 km/h, paper vehicle):\n")
        print("| " + " | ".join(header) + " |")
        print("|" + " --- |" * len(header))
        for name in names:
            cells = [f"{100 * worst[(group, name, t)]:.1f} %" for t in times]
            print(f"| {name} | " + " | ".join(cells) + f" | {growth.get(name, float('nan')):.2f} |")


if __name__ == "__main__":
    main()
