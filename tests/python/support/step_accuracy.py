"""How far the main job's traces are from the continuous-time references (not a test).

    python tests/python/support/step_accuracy.py results        # after `cargo run --release`

For every controller trace <run>.csv in the folder that has a reference in
tests/reference/controllers/ or tests/reference/hinf/, prints per signal (x_b, phi, u1, u2) the
largest trace error and the peak error, both relative to the reference peak (criterion 1 of
docs/MAIN_JOB.md, measured by tests/python/test_default_steps.py). The traces are interpolated
linearly at the reference's 1 ms (exact for the default --record of 1 ms; a trace sampled more
coarsely, at a step above 1 ms, adds its interpolation error).
"""

import sys
from pathlib import Path

import numpy as np

REFERENCES = [Path(__file__).resolve().parents[2] / "reference" / folder for folder in ("controllers", "hinf")]


def main(folder: str) -> None:
    for ref_path in sorted(p for folder in REFERENCES for p in folder.glob("*.csv")):
        run_path = Path(folder) / ref_path.name
        if not run_path.is_file():
            continue
        run = np.genfromtxt(run_path, delimiter=",", names=True)
        ref = np.genfromtxt(ref_path, delimiter=",", names=True)
        keep = ref["time"] <= run["time"][-1] + 1e-12
        parts = []
        for s in ("x_b", "phi", "u1", "u2"):
            y = np.interp(ref["time"][keep], run["time"], run[s])
            peak = np.max(np.abs(ref[s][keep]))
            parts.append(f"{s}: trace {np.max(np.abs(y - ref[s][keep])) / peak:.2e}, "
                         f"peak {np.max(np.abs(run[s])) / peak - 1:+.2e}")
        print(f"{ref_path.stem:30s} " + "; ".join(parts))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results")
