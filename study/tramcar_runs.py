"""Running TramcarBrake.fmu with fmpy: one run per case, in a process pool or on a Dask cluster.

This module is the only place where the study touches the model, and it touches it only through
the FMU (fmpy, FMI 2.0 Co-Simulation): there is no second copy of the physics anywhere in study/.
It is self-contained (fmpy and numpy only) so that it can be shipped to Dask workers with
`Client.upload_file`.

A case is a plain dict (picklable):

    {"key": any hashable label, "start_values": {FMU variable: value},
     "stop_time": s, "output_interval": s, "series": [output names to keep as time series]}

and its result is a dict with the final value of every recorded output, the calculated
parameters read after initialization, and (if asked for) the time series.

The fast path (`FastRunner`, `run_final`) is for every study that needs only final values
(Monte-Carlo, reliability, sensitivity, design checks): one `fmpy.fmi2.FMU2Slave` per worker
(per thread), instantiated once; per case `fmi2Reset`, `fmi2SetupExperiment`, the parameters set,
`fmi2Enter/ExitInitializationMode`, ONE `fmi2DoStep` from 0 to the stop time (the FMU's results do
not depend on the communication step) and one `fmi2GetReal` / `fmi2GetBoolean` of the final
outputs. Cases are rows of a float array (one column per parameter), results rows of a float array
(one column per name of `FAST_OUTPUTS`; Booleans as 0.0 / 1.0).
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import math
import os
import shutil
import tempfile
import threading
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

# Outputs recorded in every run; their value at the stop time is returned as a scalar.
FINAL_OUTPUTS = [
    "brakingDistance",
    "peakRopeForce",
    "ropeForce",
    "tramcar.position",
    "tramcar.velocity",
    "peakDeceleration",
    "rope.payout",
    "absorber.absorbedEnergy",
    "absorber.plateTemperature",
    "arrestTime",
    "arrested",
    "rope.broken",
    "rope.exhausted",
    "rope.slack",
    "absorber.slipping",
]

# Calculated parameters: fixed after initialization, recorded as outputs too (fmpy records any
# variable that is named in `output`).
CALCULATED = [
    "estimatedBrakingDistance",
    "absorber.brakingForce",
    "absorber.breakawayForce",
    "rope.stiffness",
    "gravityDrive",
]


@dataclass(frozen=True)
class FmuRef:
    """How a worker finds the FMU: an extracted directory on a shared file system, the .fmu file,
    or (for remote Dask workers) the FMU's bytes. `sha256` names the FMU version in the cache."""

    sha256: str
    unzipdir: str | None = None
    path: str | None = None
    data: bytes | None = None

    @classmethod
    def from_file(cls, path: str | os.PathLike, with_data: bool = False) -> "FmuRef":
        raw = Path(path).read_bytes()
        return cls(
            sha256=hashlib.sha256(raw).hexdigest(),
            path=str(Path(path).resolve()),
            data=raw if with_data else None,
        )


# Per-process cache: sha256 -> (unzipdir, model description). Threads of one Dask worker share it.
_CACHE: dict[str, tuple[str, object]] = {}
_LOCK = threading.Lock()
_OWNED_DIRS: list[str] = []


def _cleanup() -> None:
    for d in _OWNED_DIRS:
        shutil.rmtree(d, ignore_errors=True)


atexit.register(_cleanup)


def resolve(ref: FmuRef) -> tuple[str, object]:
    """The extracted FMU directory and its model description, extracting it at most once per
    process."""
    from fmpy import extract, read_model_description

    with _LOCK:
        hit = _CACHE.get(ref.sha256)
        if hit is not None:
            return hit
        if ref.unzipdir and Path(ref.unzipdir, "modelDescription.xml").is_file():
            unzipdir = ref.unzipdir
        else:
            target = tempfile.mkdtemp(prefix="tramcar-fmu-")
            _OWNED_DIRS.append(target)
            if ref.path and Path(ref.path).is_file():
                extract(ref.path, unzipdir=target)
            elif ref.data is not None:
                fmu_file = Path(target, "TramcarBrake.fmu")
                fmu_file.write_bytes(ref.data)
                extract(str(fmu_file), unzipdir=str(Path(target, "x")))
                target = str(Path(target, "x"))
            else:
                raise FileNotFoundError(f"FMU {ref.sha256[:12]} is not reachable from this worker")
            unzipdir = target
        md = read_model_description(unzipdir)
        _CACHE[ref.sha256] = (unzipdir, md)
        return unzipdir, md


def run_case(ref: FmuRef, case: dict) -> dict:
    """Simulate one case with fmpy and return its final values (and time series if asked)."""
    from fmpy import simulate_fmu

    unzipdir, md = resolve(ref)
    series = list(case.get("series", []))
    outputs = list(dict.fromkeys(FINAL_OUTPUTS + CALCULATED + series))
    result = simulate_fmu(
        unzipdir,
        model_description=md,
        fmi_type="CoSimulation",
        start_values=dict(case.get("start_values", {})),
        stop_time=float(case.get("stop_time", 10.0)),
        output_interval=float(case.get("output_interval", 0.01)),
        output=outputs,
    )
    out: dict = {"key": case.get("key"), "start_values": dict(case.get("start_values", {}))}
    for name in outputs:
        column = result[name]
        value = column[-1]
        out[name] = bool(value) if column.dtype == np.bool_ else float(value)
    if series:
        out["series"] = {"time": np.asarray(result["time"], dtype=float)}
        for name in series:
            out["series"][name] = np.asarray(result[name])
    return out


# ---------------------------------------------------------------- the fast path (final values only)
FAST_OUTPUTS = list(dict.fromkeys(FINAL_OUTPUTS + CALCULATED))
BOOLEAN_OUTPUTS = ["arrested", "rope.broken", "rope.exhausted", "rope.slack", "absorber.slipping"]
_LOCAL = threading.local()  # per thread: sha256 -> FastRunner (an FMU instance is not shared)


class FastRunner:
    """One FMU2Slave, instantiated once, that runs case after case to its stop time in one step.

    `run(names, values, stop_times)`: `values[i, j]` is parameter `names[j]` of case i (Integer
    parameters must hold integral values); every parameter not named keeps the FMU's own start
    value (`fmi2Reset` restores them before each case). Returns an array of shape
    (len(values), len(outputs)).
    """

    def __init__(self, unzipdir: str, md, outputs: Sequence[str] = FAST_OUTPUTS):
        import ctypes

        from fmpy.fmi2 import FMU2Slave

        self._ct = ctypes
        self.md = md
        self.variables = {v.name: v for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fast")
        self.slave.instantiate()
        self.outputs = list(outputs)
        self._real_out = [i for i, n in enumerate(self.outputs) if self.variables[n].type == "Real"]
        self._bool_out = [i for i, n in enumerate(self.outputs) if self.variables[n].type == "Boolean"]
        if len(self._real_out) + len(self._bool_out) != len(self.outputs):
            raise ValueError("FastRunner reads Real and Boolean outputs only")
        if {self.outputs[i] for i in self._bool_out} != {n for n in self.outputs if n in BOOLEAN_OUTPUTS}:
            raise ValueError("BOOLEAN_OUTPUTS does not match the FMU's Boolean outputs")
        self._vr_real_out = self._vrs([self.outputs[i] for i in self._real_out])
        self._vr_bool_out = self._vrs([self.outputs[i] for i in self._bool_out])
        self._real_buf = (ctypes.c_double * len(self._real_out))()
        self._bool_buf = (ctypes.c_int * len(self._bool_out))()
        self._real_view = np.ctypeslib.as_array(self._real_buf)
        self._bool_view = np.ctypeslib.as_array(self._bool_buf)

    def _vrs(self, names):
        return (self._ct.c_uint * len(names))(*[self.variables[n].valueReference for n in names])

    def run(self, names: Sequence[str], values: np.ndarray, stop_times) -> np.ndarray:
        ct = self._ct
        values = np.atleast_2d(np.asarray(values, dtype=float))
        n = len(values)
        stops = np.broadcast_to(np.asarray(stop_times, dtype=float), (n,))
        kinds = []
        for name in names:
            var = self.variables.get(name)
            if var is None or var.causality not in ("parameter", "input"):
                raise KeyError(f"{name!r} is not a parameter or input of the FMU")
            if var.type not in ("Real", "Integer"):
                raise TypeError(f"{name}: only Real and Integer parameters can be varied")
            kinds.append(var.type)
        real_cols = [j for j, k in enumerate(kinds) if k == "Real"]
        int_cols = [j for j, k in enumerate(kinds) if k == "Integer"]
        if int_cols and np.any(values[:, int_cols] != np.round(values[:, int_cols])):
            raise ValueError("Integer parameters must be given integral values")
        vr_real, vr_int = self._vrs([names[j] for j in real_cols]), self._vrs([names[j] for j in int_cols])
        real_in, int_in = (ct.c_double * len(real_cols))(), (ct.c_int * len(int_cols))()
        real_rows = values[:, real_cols].tolist()
        int_rows = values[:, int_cols].astype(int).tolist()
        s = self.slave
        c = s.component
        out = np.empty((n, len(self.outputs)))
        nr, ni = len(real_cols), len(int_cols)
        nro, nbo = len(self._real_out), len(self._bool_out)
        for i in range(n):
            stop = float(stops[i])
            s.fmi2Reset(c)
            s.fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop)
            if nr:
                real_in[:] = real_rows[i]
                s.fmi2SetReal(c, vr_real, nr, real_in)
            if ni:
                int_in[:] = int_rows[i]
                s.fmi2SetInteger(c, vr_int, ni, int_in)
            s.fmi2EnterInitializationMode(c)
            s.fmi2ExitInitializationMode(c)
            s.fmi2DoStep(c, 0.0, stop, 1)
            s.fmi2GetReal(c, self._vr_real_out, nro, self._real_buf)
            s.fmi2GetBoolean(c, self._vr_bool_out, nbo, self._bool_buf)
            row = out[i]
            row[self._real_out] = self._real_view
            row[self._bool_out] = self._bool_view != 0
        return out


def fast_runner(ref: FmuRef) -> FastRunner:
    """This thread's FastRunner for the FMU `ref` (created, and the FMU instantiated, once)."""
    cache = getattr(_LOCAL, "runners", None)
    if cache is None:
        cache = _LOCAL.runners = {}
    runner = cache.get(ref.sha256)
    if runner is None:
        unzipdir, md = resolve(ref)
        runner = cache[ref.sha256] = FastRunner(unzipdir, md)
    return runner


def run_final_chunk(ref: FmuRef, names: Sequence[str], values: np.ndarray, stop_times) -> np.ndarray:
    """Final outputs (columns FAST_OUTPUTS) of a block of cases, on this worker's FastRunner."""
    return fast_runner(ref).run(list(names), values, stop_times)


def run_final(
    ref_path: str | os.PathLike,
    names: Sequence[str],
    values: np.ndarray,
    stop_times=10.0,
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "FMU runs",
    chunk: int | None = None,
    pool: bool | None = None,
):
    """Final outputs of every case through the fast path, as a pandas DataFrame with the columns
    FAST_OUTPUTS (bool for BOOLEAN_OUTPUTS, float otherwise), in the order of the rows of `values`.

    `workers` <= 1 and no scheduler: in this process (unless `pool` is True). Otherwise a ProcessPoolExecutor with
    `workers` processes (each loads the FMU once) or, with `scheduler`, a Dask distributed
    scheduler (the FMU's bytes scattered to the workers, this module uploaded where missing).
    The cases go out in blocks of `chunk` rows; the progress bar counts runs.
    """
    import pandas as pd

    values = np.atleast_2d(np.asarray(values, dtype=float))
    if values.shape[1] != len(names):
        raise ValueError(f"values has {values.shape[1]} columns for {len(names)} names")
    n = len(values)
    stops = np.array(np.broadcast_to(np.asarray(stop_times, dtype=float), (n,)))
    def blocks(parts: int, largest: int) -> list[tuple[int, int]]:
        size = chunk or int(min(largest, max(50, math.ceil(n / parts))))
        return [(a, min(a + size, n)) for a in range(0, n, size)]

    # 16 blocks per local worker (at most 2000 rows: a smooth progress bar)
    bounds = blocks(max(1, workers) * 16, 2000)
    out = np.empty((n, len(FAST_OUTPUTS)))
    names = list(names)

    def frame(a):
        df = pd.DataFrame(a, columns=FAST_OUTPUTS)
        return df.astype({k: bool for k in BOOLEAN_OUTPUTS})

    if n == 0:
        return frame(out)
    if scheduler:
        from dask.distributed import Client, as_completed as dask_as_completed

        ref = FmuRef.from_file(ref_path, with_data=True)
        with Client(scheduler) as client:
            _ensure_module(client)
            # 4 blocks per worker thread of the cluster: a Dask task costs more than a pool's
            # (1250-row blocks made 2 workers 1.5x one, 5000-row blocks 1.7x; BENCHMARKS.md 5)
            bounds = blocks(4 * max(1, sum(client.nthreads().values())), 50_000)
            [ref_future] = client.scatter([ref], broadcast=True)
            futures = [client.submit(run_final_chunk, ref_future, names, values[a:b], stops[a:b], pure=False)
                       for a, b in bounds]
            where = {f.key: ab for f, ab in zip(futures, bounds)}
            with _progress(n, progress, desc) as bar:
                for future in dask_as_completed(futures):
                    a, b = where[future.key]
                    out[a:b] = future.result()
                    bar.update(b - a)
    elif not (pool if pool is not None else workers > 1):
        base = FmuRef.from_file(ref_path)
        with _progress(n, progress, desc) as bar:
            for a, b in bounds:
                out[a:b] = run_final_chunk(base, names, values[a:b], stops[a:b])
                bar.update(b - a)
    else:
        from fmpy import extract

        base = FmuRef.from_file(ref_path)
        unzipdir = tempfile.mkdtemp(prefix="tramcar-fmu-")
        try:
            extract(base.path, unzipdir=unzipdir)
            ref = FmuRef(sha256=base.sha256, unzipdir=unzipdir, path=base.path)
            with ProcessPoolExecutor(max_workers=max(1, workers)) as executor, _progress(n, progress, desc) as bar:
                futures = {executor.submit(run_final_chunk, ref, names, values[a:b], stops[a:b]): (a, b)
                           for a, b in bounds}
                for future in as_completed(futures):
                    a, b = futures[future]
                    out[a:b] = future.result()
                    bar.update(b - a)
        finally:
            shutil.rmtree(unzipdir, ignore_errors=True)
    return frame(out)


class FastPool:
    """The fast path opened once for many blocks: for algorithms (FORM, importance sampling, subset
    simulation) that ask for the final outputs of many small blocks of cases one after the other,
    where opening a pool per block (as `run_final` does) would cost more than the runs.

        with FastPool(fmu, workers=2) as pool:
            out = pool.run(names, values, stop_times)   # array, columns FAST_OUTPUTS

    `workers` <= 1 and no `scheduler`: in this process. Otherwise a ProcessPoolExecutor with
    `workers` processes or a Dask distributed scheduler (the FMU's bytes scattered once), as in
    `run_final`. A block of fewer than `small` rows runs in this process (a round trip to a worker
    costs more than a few runs); results do not depend on where a row runs. `runs` counts every
    case run; the progress bar (tqdm, total unknown) counts them too.
    """

    def __init__(self, ref_path, workers: int = 2, scheduler: str | None = None, progress: bool = True,
                 desc: str = "FMU runs", small: int = 64):
        self.ref_path, self.workers, self.scheduler = ref_path, max(1, int(workers)), scheduler
        self.progress, self.desc, self.small = progress, desc, small
        self.runs = 0
        self._executor = self._client = self._ref_future = self._unzipdir = self._bar = None
        self._local = FmuRef.from_file(ref_path)

    def __enter__(self) -> "FastPool":
        if self.scheduler:
            from dask.distributed import Client

            self._client = Client(self.scheduler)
            _ensure_module(self._client)
            [self._ref_future] = self._client.scatter([FmuRef.from_file(self.ref_path, with_data=True)],
                                                      broadcast=True)
        elif self.workers > 1:
            from fmpy import extract

            self._unzipdir = tempfile.mkdtemp(prefix="tramcar-fmu-")
            extract(self._local.path, unzipdir=self._unzipdir)
            self._pool_ref = FmuRef(sha256=self._local.sha256, unzipdir=self._unzipdir, path=self._local.path)
            self._executor = ProcessPoolExecutor(max_workers=self.workers)
        self._bar = _progress(None, self.progress, self.desc)
        self._bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)
        if self._executor is not None:
            self._executor.shutdown()
        if self._client is not None:
            self._client.close()
        if self._unzipdir:
            shutil.rmtree(self._unzipdir, ignore_errors=True)

    def run(self, names: Sequence[str], values: np.ndarray, stop_times) -> np.ndarray:
        values = np.atleast_2d(np.asarray(values, dtype=float))
        n = len(values)
        stops = np.array(np.broadcast_to(np.asarray(stop_times, dtype=float), (n,)))
        names = list(names)
        out = np.empty((n, len(FAST_OUTPUTS)))
        if n == 0:
            return out
        parallel = self._executor is not None or self._client is not None
        if not parallel or n < self.small:
            out[:] = run_final_chunk(self._local, names, values, stops)
        else:
            threads = sum(self._client.nthreads().values()) if self._client is not None else self.workers
            size = max(16, math.ceil(n / (4 * max(1, threads))))
            bounds = [(a, min(a + size, n)) for a in range(0, n, size)]
            if self._client is not None:
                futures = [self._client.submit(run_final_chunk, self._ref_future, names, values[a:b], stops[a:b],
                                               pure=False) for a, b in bounds]
                for (a, b), f in zip(bounds, futures):
                    out[a:b] = f.result()
            else:
                futures = [self._executor.submit(run_final_chunk, self._pool_ref, names, values[a:b], stops[a:b])
                           for a, b in bounds]
                for (a, b), f in zip(bounds, futures):
                    out[a:b] = f.result()
        self.runs += n
        self._bar.update(n)
        return out


def _ensure_module(client) -> None:
    """Probe with a standard-library function: a worker without this module could not unpickle
    one of ours. Upload the module only where it is missing (an in-process worker has it)."""
    specs = client.run(importlib.util.find_spec, "tramcar_runs")
    if any(spec is None for spec in specs.values()):
        client.upload_file(__file__)


def _run_keyed(ref: FmuRef, case: dict) -> dict:
    return run_case(ref, case)


def run_cases(
    ref_path: str | os.PathLike,
    cases: Sequence[dict],
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "FMU runs",
) -> list[dict]:
    """Run every case and return the results in the order of `cases`.

    Default: a ProcessPoolExecutor with `workers` processes (the FMU is extracted once here and
    the workers read that directory). `scheduler`: the address of a Dask distributed scheduler;
    the FMU's bytes are scattered to the workers (so they need no shared file system) and this
    module is uploaded to any worker that cannot import it.
    """
    cases = list(cases)
    if not cases:
        return []
    if scheduler:
        return _run_dask(ref_path, cases, scheduler, progress, desc)
    return _run_pool(ref_path, cases, workers, progress, desc)


def _progress(total: int, progress: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not progress, desc=desc, unit="run", leave=False)


def _run_pool(ref_path, cases, workers, progress, desc) -> list[dict]:
    from fmpy import extract

    base = FmuRef.from_file(ref_path)
    unzipdir = tempfile.mkdtemp(prefix="tramcar-fmu-")
    try:
        extract(base.path, unzipdir=unzipdir)
        ref = FmuRef(sha256=base.sha256, unzipdir=unzipdir, path=base.path)
        results: list[dict | None] = [None] * len(cases)
        if workers <= 1:
            with _progress(len(cases), progress, desc) as bar:
                for i, case in enumerate(cases):
                    results[i] = run_case(ref, case)
                    bar.update()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool, _progress(len(cases), progress, desc) as bar:
                futures = {pool.submit(_run_keyed, ref, case): i for i, case in enumerate(cases)}
                for future in as_completed(futures):
                    results[futures[future]] = future.result()
                    bar.update()
        return results  # type: ignore[return-value]
    finally:
        # Drop this process's cache entry: the directory goes away now.
        with _LOCK:
            if _CACHE.get(base.sha256, (None,))[0] == unzipdir:
                del _CACHE[base.sha256]
        shutil.rmtree(unzipdir, ignore_errors=True)


def _run_dask(ref_path, cases, scheduler, progress, desc) -> list[dict]:
    from dask.distributed import Client, as_completed as dask_as_completed

    ref = FmuRef.from_file(ref_path, with_data=True)
    with Client(scheduler) as client:
        _ensure_module(client)
        [ref_future] = client.scatter([ref], broadcast=True)
        futures = [client.submit(run_case, ref_future, case, pure=False) for case in cases]
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[dict | None] = [None] * len(cases)
        with _progress(len(cases), progress, desc) as bar:
            for future in dask_as_completed(futures):
                results[index[future.key]] = future.result()
                bar.update()
        return results  # type: ignore[return-value]


def start_values_of(fmu_path: str | os.PathLike) -> dict:
    """Start values of every parameter and input of the FMU (its own defaults)."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu_path))
    out = {}
    for var in md.modelVariables:
        if var.causality in ("parameter", "input") and var.start is not None:
            if var.type == "Integer":
                out[var.name] = int(var.start)
            elif var.type == "Boolean":
                out[var.name] = var.start in (True, "true", "1")
            else:
                out[var.name] = float(var.start)
    return out


def arrival_at_door(series: dict) -> tuple[float, float] | None:
    """Door-arrival time and velocity from a run-up run's recorded FMU outputs.

    Takes the last communication point before `tramcar.position` reaches 0 and advances it to
    x = 0 with the FMU's own `tramcar.acceleration` at that point (constant-acceleration
    kinematics: v^2 = v_k^2 + 2 a_k (0 - x_k)); in the approach phase the acceleration is constant,
    so this only bridges the last fraction of one communication interval. None if the car never
    reaches the door.
    """
    t = series["time"]
    x = series["tramcar.position"]
    v = series["tramcar.velocity"]
    a = series["tramcar.acceleration"]
    reached = np.nonzero(x >= 0.0)[0]
    if reached.size == 0 or reached[0] == 0:
        return None
    k = int(reached[0]) - 1
    vk, xk, ak = float(v[k]), float(x[k]), float(a[k])
    v_door_sq = vk * vk + 2.0 * ak * (0.0 - xk)
    v_door = math.sqrt(max(v_door_sq, 0.0))
    dt = (v_door - vk) / ak if ak > 0 else 0.0
    return float(t[k]) + dt, v_door


__all__ = [
    "FmuRef",
    "run_case",
    "run_cases",
    "start_values_of",
    "arrival_at_door",
    "FINAL_OUTPUTS",
    "CALCULATED",
    "FAST_OUTPUTS",
    "BOOLEAN_OUTPUTS",
    "FastRunner",
    "fast_runner",
    "run_final",
    "run_final_chunk",
    "FastPool",
]

