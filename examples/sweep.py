"""Parameter sweep of the half-car closed loops on Dask: speed x bump height x controller.

Follows fmpy's parameter-variation example (fmpy/examples/parameter_variation.py): the runs are
split into partitions of a dask.bag; each partition instantiates its FMUs once (HalfCar plus one
instance per controller it meets) and resets them between runs. A controller, whose parameters are
the same in every run, is initialized once per partition and brought back to that state
(fmi2SetFMUstate) for each further run, so its design runs once. Each run is the closed loop of the
pytest master tests/python/support/cosim.py and of the main job: at every communication point the plant's
outputs go to the controller inputs of the same name, the controller's u1, u2 (direct feedthrough)
to the plant, then the first derivatives of both along the same connections where the FMUs declare
them (fmi2GetRealOutputDerivatives -> fmi2SetRealInputDerivatives; --hold: none), then both FMUs
step. Each run's step is its controller FMU's DefaultExperiment stepSize (HalfCar's for
"OpenLoop", which runs the plant alone), unless --step is given.

Controllers are discovered from fmu/*.fmu (every FMU with outputs u1, u2 other than the
plant); the FMUs are read from fmu/ (run `cargo build --release` first). The FMU files travel to the
workers inside the task graph (one dask.delayed of their bytes), so the script runs unchanged on a
remote cluster that shares no file system with this machine.

    python examples/sweep.py                              # LocalCluster on this machine
    python examples/sweep.py --scheduler tcp://host:8786  # an existing Dask cluster
    python examples/sweep.py --speeds 30,60,90 --heights 0.05,0.1 --controllers CentralizedPI,SequentialPID

Writes results/sweep.csv (one row per run) and results/sweep.png (needs matplotlib; --no-plot skips
it). Columns: peak |x_b|, peak |phi|, peak actuator force max(|u1|, |u2|), the largest front and rear
tyre extension, the static tyre compressions (m_b g b2/(b1+b2) + m_wf g)/k_tf and
(m_b g b1/(b1+b2) + m_wr g)/k_tr, g = 9.81, and whether the tyre lifts off (extension above the
static compression).
"""

from __future__ import annotations

import argparse
import csv
import ctypes
import hashlib
import itertools
import os
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
PLANT = "HalfCar"
OPEN_LOOP = "OpenLoop"
G = 9.81
RECORDED = ("x_b", "phi", "tyre_deflection_front", "tyre_deflection_rear")


@dataclass(frozen=True)
class Run:
    index: int
    controller: str
    speed_kmh: float
    bump_height: float


@dataclass(frozen=True)
class Settings:
    # None: each run at its controller FMU's DefaultExperiment step (`steps`).
    step: float | None = None
    t_end: float = 2.5
    bump_time: float = 0.2
    interpolate: bool = True
    # DefaultExperiment stepSize per controller (OpenLoop: HalfCar's), read on the client.
    steps: dict = field(default_factory=dict)


def default_steps(names, fmu_dir: Path = REPO / "fmu") -> dict[str, float]:
    """The DefaultExperiment stepSize of each FMU (OpenLoop: HalfCar's)."""
    out = {}
    for name in names:
        with zipfile.ZipFile(fmu_dir / f"{PLANT if name == OPEN_LOOP else name}.fmu") as archive:
            experiment = ET.fromstring(archive.read("modelDescription.xml")).find("DefaultExperiment")
        if experiment is None or experiment.get("stepSize") is None:
            sys.exit(f"{name}: its modelDescription states no DefaultExperiment stepSize: give --step")
        out[name] = float(experiment.get("stepSize"))
    return out


def discover_controllers(fmu_dir: Path = REPO / "fmu") -> list[str]:
    """Every packaged FMU with outputs u1 and u2, other than the plant, sorted by name."""
    found = []
    for path in sorted(fmu_dir.glob("*.fmu")):
        with zipfile.ZipFile(path) as archive:
            root = ET.fromstring(archive.read("modelDescription.xml"))
        outputs = {v.get("name") for v in root.iter("ScalarVariable") if v.get("causality") == "output"}
        identifier = root.get("modelName")
        if identifier != PLANT and {"u1", "u2"} <= outputs:
            found.append(identifier)
    return found


def make_runs(controllers, speeds_kmh, heights) -> list[Run]:
    combos = itertools.product(controllers, speeds_kmh, heights)
    return [Run(i, c, float(v), float(h)) for i, (c, v, h) in enumerate(combos)]


def read_fmus(names, fmu_dir: Path = REPO / "fmu") -> dict[str, bytes]:
    out = {}
    for name in names:
        path = fmu_dir / f"{name}.fmu"
        if not path.is_file():
            sys.exit(f"{path} missing: run `cargo build --release` first")
        out[name] = path.read_bytes()
    return out


# ------------------------------------------------------------------------------ on the workers

_EXTRACTED: dict[str, str] = {}


def _extract(name: str, data: bytes) -> str:
    """Unzips an FMU once per worker process (keyed by its content)."""
    key = hashlib.sha256(data).hexdigest()[:16]
    if key not in _EXTRACTED:
        target = Path(tempfile.gettempdir()) / f"halfcar_sweep_{os.getpid()}_{name}_{key}"
        if not target.exists():
            partial = target.with_name(target.name + ".partial")
            partial.mkdir(parents=True, exist_ok=True)
            fmu_file = partial / f"{name}.fmu"
            fmu_file.write_bytes(data)
            with zipfile.ZipFile(fmu_file) as z:
                z.extractall(partial)
            partial.rename(target)
        _EXTRACTED[key] = str(target)
    return _EXTRACTED[key]


class _Instance:
    """One FMU2Slave, instantiated once, reset between runs."""

    def __init__(self, name: str, data: bytes, instance_name: str):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        unzipdir = _extract(name, data)
        self.md = read_model_description(unzipdir)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.slave.instantiate(loggingOn=False)
        self.fresh = True
        self.initialized = None

    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def interpolates_into(self, consumer: "_Instance") -> bool:
        """This FMU gives first derivatives of its outputs and `consumer` takes them."""
        return self.md.coSimulation.maxOutputDerivativeOrder >= 1 and consumer.md.coSimulation.canInterpolateInputs

    def start(self, parameters: dict, keep_initialized: bool = False):
        """The instance initialized with `parameters` at t = 0. With `keep_initialized` (the same
        parameters every run) the state right after the first initialization is kept
        (fmi2GetFMUstate) and restored for each later run (fmi2SetFMUstate), so the FMU's work at
        initialization (a controller's design, the H-infinity synthesis) is done once."""
        s = self.slave
        if keep_initialized and self.initialized is not None:
            s.setFMUstate(self.initialized)
            return
        if not self.fresh:
            s.reset()
        self.fresh = False
        s.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            if self.types[name] == "Boolean":
                s.setBoolean([self.vr[name]], [bool(value)])
            else:
                s.setReal([self.vr[name]], [float(value)])
        s.enterInitializationMode()
        s.exitInitializationMode()
        if keep_initialized and self.md.coSimulation.canGetAndSetFMUstate:
            self.initialized = s.getFMUstate()

    def close(self):
        if self.initialized is not None:
            self.slave.freeFMUstate(self.initialized)
        self.slave.terminate()
        self.slave.freeInstance()


def _refs(vr: dict, names) -> ctypes.Array:
    from fmpy.fmi2 import fmi2ValueReference

    return (fmi2ValueReference * len(names))(*[vr[n] for n in names])


def _simulate(plant: _Instance, ctrl: _Instance | None, run: Run, settings: Settings) -> dict:
    """One run of the bump; returns the row of the table."""
    from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2True

    plant_params = {"speed": run.speed_kmh / 3.6, "bump_height": run.bump_height, "bump_time": settings.bump_time}
    plant.start(plant_params)
    h = settings.step or settings.steps[run.controller]
    n = int(round(settings.t_end / h))
    k_rec = len(RECORDED)
    trace = (fmi2Real * ((n + 1) * k_rec))()
    forces = (fmi2Real * (2 * (n + 1)))()
    rec = _refs(plant.vr, RECORDED)
    pc, P = plant.slave.component, plant.slave
    if ctrl is not None:
        ctrl.start({}, keep_initialized=True)
        links = [name for name in ctrl.names("input") if name in plant.names("output")]
        y_refs, c_in = _refs(plant.vr, links), _refs(ctrl.vr, links)
        c_out, p_in = _refs(ctrl.vr, ["u1", "u2"]), _refs(plant.vr, ["u1", "u2"])
        y = (fmi2Real * len(links))()
        cc, C = ctrl.slave.component, ctrl.slave
        nl = len(links)
        ramp_to_controller = settings.interpolate and plant.interpolates_into(ctrl)
        ramp_to_plant = settings.interpolate and ctrl.interpolates_into(plant)
        dy, du = (fmi2Real * nl)(), (fmi2Real * 2)()
        ones_y, ones_u = (fmi2Integer * nl)(*([1] * nl)), (fmi2Integer * 2)(1, 1)
    size = ctypes.sizeof(fmi2Real)
    real_p = ctypes.POINTER(fmi2Real)
    trace_at, forces_at = ctypes.addressof(trace), ctypes.addressof(forces)
    # The C functions themselves (fmpy's ctypes prototypes), without fmpy's per-call wrapper: the
    # statuses of a communication point are or-ed and checked once (any bit above fmi2Warning,
    # 1, is fmi2Discard, fmi2Error or fmi2Fatal; the FMU's logger has said why).
    p_get, p_set, p_step = (getattr(P.dll, f) for f in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep"))
    p_get_derivatives = getattr(P.dll, "fmi2GetRealOutputDerivatives")
    p_set_derivatives = getattr(P.dll, "fmi2SetRealInputDerivatives")
    if ctrl is not None:
        c_get, c_set, c_step = (getattr(C.dll, f) for f in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep"))
        c_get_derivatives = getattr(C.dll, "fmi2GetRealOutputDerivatives")
        c_set_derivatives = getattr(C.dll, "fmi2SetRealInputDerivatives")
    for k in range(n + 1):
        t = k * h
        status = 0
        if ctrl is not None:
            u = ctypes.cast(forces_at + 2 * k * size, real_p)
            status |= p_get(pc, y_refs, nl, y)
            status |= c_set(cc, c_in, nl, y)
            status |= c_get(cc, c_out, 2, u)
            status |= p_set(pc, p_in, 2, u)
            # After the values (fmi2SetReal ends a ramp); dy/dt once the plant has u(t).
            if ramp_to_controller:
                status |= p_get_derivatives(pc, y_refs, nl, ones_y, dy)
                status |= c_set_derivatives(cc, c_in, nl, ones_y, dy)
            if ramp_to_plant:
                status |= c_get_derivatives(cc, c_out, 2, ones_u, du)
                status |= p_set_derivatives(pc, p_in, 2, ones_u, du)
        status |= p_get(pc, rec, k_rec, ctypes.cast(trace_at + k * k_rec * size, real_p))
        if k < n:
            status |= p_step(pc, t, h, fmi2True)
            if ctrl is not None:
                status |= c_step(cc, t, h, fmi2True)
        if status & ~1:
            raise RuntimeError(f"{run}: an fmi2 call failed at t = {t} s (status {status}; see the FMU's log)")
    data = np.frombuffer(trace, dtype=np.float64).reshape(n + 1, k_rec)
    u = np.frombuffer(forces, dtype=np.float64).reshape(n + 1, 2)
    p = {name: plant.slave.getReal([plant.vr[name]])[0]
         for name in ("m_b", "b1", "b2", "m_wf", "m_wr", "k_tf", "k_tr")}
    static_front = (p["m_b"] * G * p["b2"] / (p["b1"] + p["b2"]) + p["m_wf"] * G) / p["k_tf"]
    static_rear = (p["m_b"] * G * p["b1"] / (p["b1"] + p["b2"]) + p["m_wr"] * G) / p["k_tr"]
    tyre_front = float(np.max(data[:, 2]))
    tyre_rear = float(np.max(data[:, 3]))
    finite = bool(np.all(np.isfinite(data)) and np.all(np.isfinite(u)))
    return {
        **asdict(run),
        "step": h,
        "t_end": settings.t_end,
        "peak_x_b": float(np.max(np.abs(data[:, 0]))),
        "peak_phi": float(np.max(np.abs(data[:, 1]))),
        "peak_force": float(np.max(np.abs(u))),
        "max_tyre_deflection_front": tyre_front,
        "max_tyre_deflection_rear": tyre_rear,
        "static_deflection_front": static_front,
        "static_deflection_rear": static_rear,
        "lift_off_front": tyre_front > static_front,
        "lift_off_rear": tyre_rear > static_rear,
        "finite": finite,
    }


def simulate_partition(runs, fmus: dict[str, bytes], settings) -> list[dict]:
    """The worker function of one partition: one instance per FMU, reset between runs.

    `runs` and `settings` arrive as plain dicts (the Run and Settings fields): a worker unpickles
    them without importing this file."""
    runs = [r if isinstance(r, Run) else Run(**r) for r in runs]
    settings = settings if isinstance(settings, Settings) else Settings(**settings)
    instances: dict[str, _Instance] = {}
    try:
        rows = []
        for run in runs:
            if PLANT not in instances:
                instances[PLANT] = _Instance(PLANT, fmus[PLANT], f"plant_{os.getpid()}_{run.index}")
            ctrl = None
            if run.controller != OPEN_LOOP:
                if run.controller not in instances:
                    instances[run.controller] = _Instance(run.controller, fmus[run.controller],
                                                          f"{run.controller}_{os.getpid()}_{run.index}")
                ctrl = instances[run.controller]
            rows.append(_simulate(instances[PLANT], ctrl, run, settings))
        return rows
    finally:
        for instance in instances.values():
            instance.close()


# ------------------------------------------------------------------------------ on the client


def sweep(runs: list[Run], fmus: dict[str, bytes], settings: Settings, npartitions: int) -> list[dict]:
    """Runs `runs` on the current Dask scheduler (the active distributed Client), in order of index.

    Run as a script, this file is __main__ and Dask ships its functions by value (cloudpickle), so
    the workers need only fmpy and numpy, not this file. Imported as a module, the workers must be
    able to import it under the same name."""
    import dask
    from dask import bag

    shipped = dask.delayed(fmus, pure=True, traverse=False)
    b = bag.from_sequence([asdict(r) for r in runs], npartitions=max(1, min(npartitions, len(runs))))
    rows = b.map_partitions(simulate_partition, shipped, asdict(settings)).compute()
    return sorted(rows, key=lambda r: r["index"])


def serial(runs: list[Run], fmus: dict[str, bytes], settings: Settings) -> list[dict]:
    """The same runs in this process, one partition."""
    return simulate_partition(runs, fmus, settings)


def write_csv(rows: list[dict], path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})


def plot(rows: list[dict], path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    heights = sorted({r["bump_height"] for r in rows})
    styles = ["-", "--", ":", "-."]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    for ci, c in enumerate(controllers):
        for hi, h in enumerate(heights):
            sel = sorted((r for r in rows if r["controller"] == c and r["bump_height"] == h), key=lambda r: r["speed_kmh"])
            v = [r["speed_kmh"] for r in sel]
            style = dict(color=f"C{ci}", linestyle=styles[hi % len(styles)], marker="o", markersize=3)
            label = f"{c}, H = {h:g} m"
            axes[0].plot(v, [r["peak_x_b"] * 1e3 for r in sel], label=label, **style)
            axes[1].plot(v, [r["peak_force"] / 1e3 for r in sel], **style)
            axes[2].plot(v, [r["max_tyre_deflection_front"] / r["static_deflection_front"] for r in sel], **style)
    axes[0].set(yscale="log", ylabel="peak |x_b| (mm)", title="body heave")
    axes[1].set(ylabel="peak actuator force (kN)", title="effort")
    axes[2].axhline(1.0, color="k", linewidth=0.8)
    axes[2].set(ylabel="max front tyre extension / static compression", title="tyre lift-off above 1")
    for ax in axes:
        ax.set_xlabel("speed (km/h)")
        ax.grid(True, alpha=0.3)
    fig.legend(loc="lower center", ncol=min(4, len(controllers) * len(heights)), fontsize=7)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def step_text(settings: Settings) -> str:
    if settings.step is not None:
        return f"step {settings.step:g} s"
    return "steps " + ", ".join(f"{name} {step:g} s" for name, step in settings.steps.items())


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scheduler", help="address of an existing Dask scheduler (default: a LocalCluster here)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster workers (default: one per core)")
    ap.add_argument("--speeds", type=floats, default=[30.0, 60.0, 90.0], help="km/h, comma separated")
    ap.add_argument("--heights", type=floats, default=[0.05, 0.1], help="bump heights H in m, comma separated")
    ap.add_argument("--controllers", default="all",
                    help=f"comma-separated controllers, 'all' (discovered, plus {OPEN_LOOP}) or 'discovered'")
    ap.add_argument("--step", type=float, default=None,
                    help="one communication step in s for every run (default: each controller FMU's DefaultExperiment "
                         "stepSize, HalfCar's for OpenLoop)")
    ap.add_argument("--hold", action="store_true",
                    help="hold the inputs over each step instead of passing first-order input derivatives "
                         "(needs much smaller steps, docs/MAIN_JOB.md)")
    ap.add_argument("--t-end", type=float, default=Settings.t_end, help="end time in s")
    ap.add_argument("--bump-time", type=float, default=Settings.bump_time, help="time the front wheel meets the bump")
    ap.add_argument("--partitions", type=int, default=0, help="dask.bag partitions (default: 2 per worker)")
    ap.add_argument("--out", type=Path, default=REPO / "results" / "sweep", help="output stem (.csv, .png)")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)

    discovered = discover_controllers()
    if args.controllers == "all":
        controllers = [OPEN_LOOP] + discovered
    elif args.controllers == "discovered":
        controllers = discovered
    else:
        controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
        unknown = set(controllers) - set(discovered) - {OPEN_LOOP}
        if unknown:
            sys.exit(f"unknown controllers {sorted(unknown)}; discovered: {discovered}")
    runs = make_runs(controllers, args.speeds, args.heights)
    fmus = read_fmus([PLANT] + [c for c in controllers if c != OPEN_LOOP])
    settings = Settings(step=args.step, t_end=args.t_end, bump_time=args.bump_time, interpolate=not args.hold,
                        steps=default_steps(controllers))

    from dask.distributed import Client, LocalCluster

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
    try:
        n_workers = len(client.scheduler_info()["workers"]) or 1
        npartitions = args.partitions or 2 * n_workers
        print(f"{len(runs)} runs ({len(controllers)} controllers x {len(args.speeds)} speeds x {len(args.heights)} heights), "
              f"{step_text(settings)} to {settings.t_end:g} s, inputs {'held' if not settings.interpolate else 'interpolated'}, "
              f"{npartitions} partitions on {n_workers} workers")
        t0 = time.perf_counter()
        rows = sweep(runs, fmus, settings, npartitions)
        elapsed = time.perf_counter() - t0
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"done in {elapsed:.1f} s")
    write_csv(rows, args.out.with_suffix(".csv"))
    print(f"wrote {args.out.with_suffix('.csv')}")
    for r in rows:
        flag = "LIFT-OFF" if r["lift_off_front"] else ""
        print(f"  {r['controller']:30s} {r['speed_kmh']:6.1f} km/h H {r['bump_height']:5.3f} m: peak x_b {r['peak_x_b'] * 1e3:8.4f} mm,"
              f" force {r['peak_force'] / 1e3:7.3f} kN, front tyre {r['max_tyre_deflection_front'] * 1e3:6.2f} / "
              f"{r['static_deflection_front'] * 1e3:5.2f} mm {flag}")
    if not args.no_plot:
        try:
            plot(rows, args.out.with_suffix(".png"))
            print(f"wrote {args.out.with_suffix('.png')}")
        except ImportError:
            print("matplotlib not installed: no plot (pip install matplotlib)")
    return rows


if __name__ == "__main__":
    main()
