#!/usr/bin/env python3
"""Instructions per communication point of every packaged FMU, counted by callgrind.

For each fmu/<Id>.fmu: unpack it, compile bench/communication_point.c (a plain C loop that dlopens
the FMU's binary and calls fmi2SetReal(inputs) + fmi2DoStep(h) + fmi2GetReal(outputs) per point,
the inputs changing every point), run it under `valgrind --tool=callgrind` for two step counts and
print (instructions(N2) - instructions(N1)) / (N2 - N1): the cost of one communication point
without the set-up. Instruction counts are repeatable on a loaded machine, where times are not.

    python3 bench/callgrind.py [--fmu-dir fmu] [--steps 1000,3000] [--honest]

What is called: HalfCar sets u1, u2 and reads its first 10 outputs (the eight states and the two
suspension deflections) at h = 1e-3 s (before the bump: no split step); a controller sets all its
inputs and reads u1, u2 at its DefaultExperiment step; Road has no inputs and reads road_front,
road_rear at its DefaultExperiment step, once with its default bump (off the bump during the
count: the cost of the call chain) and once with an ISO 8608 road (profile 4: two Hermite
evaluations per point). Needs valgrind and a C compiler.

--honest adds three rows for HalfCar with the honest options (docs/VEHICLE.md), at h = 1e-3 s before
the bump: unilateral tyres + travel limits + actuator saturation with no switch inside the step;
the same with force_limit_front = 1 N and u1 set at every point to 0.5 N on a ramp of 1000 N/s, so
that it crosses the limit half-way through every step (one switch inside the step, entering
saturation, after the one at its start where u1 jumps back below the limit; the vehicle barely
moves, so no other surface is crossed); and every option on (the lag too) with no switch.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def interface(fmu: Path, unpack: Path) -> tuple[Path, str, list[int], list[int], float]:
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(unpack)
    root = ET.parse(unpack / "modelDescription.xml").getroot()
    identifier = root.find("CoSimulation").get("modelIdentifier")
    variables = list(root.find("ModelVariables").iter("ScalarVariable"))
    real = [v for v in variables if v.find("Real") is not None]
    inputs = [int(v.get("valueReference")) for v in real if v.get("causality") == "input"]
    outputs = [int(v.get("valueReference")) for v in real if v.get("causality") == "output"]
    if identifier == "HalfCar":
        names = {int(v.get("valueReference")): v.get("name") for v in variables}
        inputs = [vr for vr in inputs if names[vr] in ("u1", "u2")]
        outputs = outputs[:10]
        step = 1e-3
    else:
        step = float(root.find("DefaultExperiment").get("stepSize"))
    library = unpack / "binaries" / "linux64" / f"{identifier}.so"
    return library, root.get("guid"), inputs, outputs, step


def variants(fmu: Path, unpack: Path) -> list[tuple[str, list[str]]]:
    """(label, parameter settings for communication_point.c) of each configuration to count."""
    if fmu.stem != "Road":
        return [(fmu.stem, [])]
    root = ET.parse(unpack / "modelDescription.xml").getroot()
    refs = {v.get("name"): v.get("valueReference") for v in root.find("ModelVariables").iter("ScalarVariable")}
    return [("Road (bump)", []), ("Road (ISO 8608)", [f"{refs['profile']}:i=4"])]


def instructions(program: Path, arguments: list[str], out: Path) -> int:
    subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(program), *arguments],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    for line in out.read_text().splitlines():
        if line.startswith("summary:") or line.startswith("totals:"):
            return int(line.split()[1])
    raise RuntimeError(f"no instruction total in {out}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmu")
    parser.add_argument("--steps", default="1000,3000", help="the two step counts N1,N2")
    parser.add_argument("--honest", action="store_true", help="also the honest HalfCar, with and without a switch")
    args = parser.parse_args()
    n1, n2 = (int(n) for n in args.steps.split(","))
    for tool in ("valgrind", "cc"):
        if shutil.which(tool) is None:
            print(f"bench/callgrind.py: {tool} not found (Debian: apt-get install {'valgrind' if tool == 'valgrind' else 'gcc'})")
            return 2
    fmus = sorted(args.fmu_dir.glob("*.fmu"))
    if not fmus:
        print(f"bench/callgrind.py: no .fmu in {args.fmu_dir} (run `cargo build --release`)")
        return 2
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        program = work / "communication_point"
        subprocess.run(["cc", "-O2", "-Wall", "-Werror", "-o", str(program), str(REPO / "bench" / "communication_point.c"), "-ldl"],
                       check=True)
        print("| FMU | step h | inputs set | outputs read | instructions per communication point |")
        print("| --- | --- | --- | --- | --- |")
        for fmu in fmus:
            unpack = work / fmu.stem
            library, guid, inputs, outputs, step = interface(fmu, unpack)
            common = [str(library), guid, repr(step)]
            lists = [",".join(map(str, inputs)) or "-", ",".join(map(str, outputs))]
            for label, settings in variants(fmu, unpack):
                counts = [instructions(program, common[:3] + [str(n)] + lists + settings, work / f"{fmu.stem}.{n}.out")
                          for n in (n1, n2)]
                per_point = (counts[1] - counts[0]) / (n2 - n1)
                print(f"| {label} | {step:g} s | {len(inputs)} | {len(outputs)} | {per_point:,.0f} |")
            if args.honest and fmu.stem == "HalfCar":
                for label, extra in honest_cases(unpack):
                    counts = [instructions(program, common[:3] + [str(n)] + lists + extra,
                                           work / f"{fmu.stem}.{label}.{n}.out") for n in (n1, n2)]
                    per_point = (counts[1] - counts[0]) / (n2 - n1)
                    print(f"| HalfCar, {label} | {step:g} s | {len(inputs)} | {len(outputs)} | {per_point:,.0f} |")
    return 0


def honest_cases(unpack: Path) -> list[tuple[str, list[str]]]:
    """The --honest configurations as extra arguments of communication_point.c."""
    root = ET.parse(unpack / "modelDescription.xml").getroot()
    variables = {v.get("name"): v for v in root.find("ModelVariables").iter("ScalarVariable")}
    vr = {name: v.get("valueReference") for name, v in variables.items()}
    on = [f"b{vr[n]}=1" for n in ("unilateral_tyres", "travel_limits", "actuator_saturation")]
    return [
        ("tyres + stops + saturation, no switch", on),
        ("tyres + stops + saturation, u1 crosses its limit inside every step",
         on + [f"{vr['force_limit_front']}=1", f"r{vr['u1']}=0.5:1000"]),
        ("every option on (lag too), no switch", on + [f"b{vr['actuator_lag']}=1"]),
    ]


if __name__ == "__main__":
    sys.exit(main())
