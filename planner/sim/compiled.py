"""The closed loop of :func:`.simulate.simulate` stepped in C++.

Controllers that are a schedule of linear feedback (``controller.linear_schedule(t)``: TVLQR,
LQR, PD, pole placement, feedforward replay, zero) run entirely in C++: the schedule (gains,
references, feedforward) is sampled once on the control grid, and the plant step, zero-order
hold, delay, saturation, noise, impulses and the law u = u_ff - K e run in
``planner._bridge._core.run_linear_feedback_loop`` (many cases in one call:
:func:`simulate_batch`). Any other controller runs in the same C++ loop, called from it once per
control sample (``_core.run_sampled_loop``; both through :func:`simulate_compiled`). The random numbers are
drawn here in Python with the generator, order and shapes of the Python loop, so that the loops
agree with it to rounding, bit for bit where the law is the Python one
(tests/test_compiled_loop.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import SimulationError
from ..robot import Robot
from .perturbations import Perturbations


def has_linear_schedule(controller) -> bool:
    """Whether the controller's calls are its ``linear_schedule``: the method exists and the
    class defining it also defines the ``__call__`` in use (a subclass that changes the law
    keeps the Python loop)."""
    method = getattr(type(controller), "linear_schedule", None)
    if method is None:
        return False
    owner = next(c for c in type(controller).__mro__ if "linear_schedule" in c.__dict__)
    return type(controller).__call__ is owner.__call__


def _draws(rng: np.random.Generator, t_control: np.ndarray, noise, windows, nx: int, nv: int):
    """The Python loop's random numbers, in its order: per control sample the measurement draw
    (nx), then one uniform draw (nv) per torque-noise window active at that time. Returns
    (measurement draws (n x nx) or None, held joint torque noise [N m] (n x nv) or None)."""
    n = len(t_control)

    def measurement(shape):
        return rng.uniform(-1.0, 1.0, shape) if noise.kind == "uniform" else rng.standard_normal(shape)

    if not windows:  # one block: the generator's stream is the same as n draws of nx
        return (measurement((n, nx)) if noise is not None else None), None
    draws = np.empty((n, nx)) if noise is not None else None
    tau = np.empty((n, nv))
    zero = np.zeros(nv)
    for j, t in enumerate(t_control.tolist()):
        if noise is not None:
            draws[j] = measurement(nx)
        tau_j = zero.copy()
        for a, b, amplitude, mask in windows:
            if a <= t < b:
                tau_j = tau_j + amplitude * mask * rng.uniform(-1.0, 1.0, nv)
        tau[j] = tau_j
    return draws, tau


def loop_inputs(
    robot: Robot,
    schedule,
    x0: np.ndarray,
    t0: float,
    plant_dt: float,
    every: int,
    steps: int,
    perturbations: Perturbations,
    seed: int,
    max_state: float,
):
    """The compiled loop's inputs (``_core.LoopInputs``) of one run; ``schedule`` None: a loop
    whose law is called (a Python controller), no schedule to fill in."""
    from .._bridge import _extension
    from .simulate import loop_setup

    nx, nv, nu = robot.nx, robot.nv, robot.nu
    limits, amp, impulses, windows = loop_setup(robot, perturbations)
    t_control = control_times(t0, plant_dt, every, steps) if schedule is None else schedule.t
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (nx,):
        raise SimulationError(f"x0: expected {nx} values, got shape {x0.shape}")
    draws, tau_noise = _draws(
        np.random.default_rng(seed), t_control, perturbations.measurement_noise, windows, nx, nv
    )
    inputs = _extension().LoopInputs()
    inputs.x0 = x0.copy()
    inputs.t0, inputs.dt, inputs.max_state = float(t0), float(plant_dt), float(max_state)
    inputs.steps, inputs.every, inputs.delay = int(steps), int(every), int(perturbations.delay)
    inputs.angular = np.asarray(robot.angular_states, dtype=float)
    if schedule is not None:
        _fill_schedule(inputs, schedule, nx, nu)
    inputs.limits = limits
    if amp is not None:
        inputs.noise_amp, inputs.noise_draw = amp, np.ascontiguousarray(draws)
    if tau_noise is not None:
        inputs.tau_noise = tau_noise
    if impulses:
        inputs.impulse_window = np.array([[a, b] for a, b, _ in impulses], dtype=float)
        inputs.impulse_torque = np.array([torque for _, _, torque in impulses], dtype=float)
    return inputs


def _fill_schedule(inputs, schedule, nx: int, nu: int) -> None:
    n = len(schedule.t)
    x_ref, K = schedule.x_ref, schedule.K
    if x_ref.shape[1] == 0:  # a schedule without feedback
        x_ref, K = np.zeros((n, nx)), np.zeros((n, nu, nx))
    if schedule.u_ff.shape != (n, nu) or x_ref.shape != (n, nx) or K.shape != (n, nu, nx):
        raise SimulationError(
            f"linear schedule: expected u_ff {n} x {nu}, x_ref {n} x {nx}, K {n} x {nu} x {nx}; got "
            f"{schedule.u_ff.shape}, {x_ref.shape}, {K.shape}"
        )
    inputs.u_ff = np.ascontiguousarray(schedule.u_ff, dtype=float)
    inputs.x_ref = np.ascontiguousarray(x_ref, dtype=float)
    inputs.K = np.ascontiguousarray(K, dtype=float).reshape(n, nu * nx)
    inputs.wrap = np.asarray(schedule.wrap, dtype=float)


def control_times(t0: float, plant_dt: float, every: int, steps: int) -> np.ndarray:
    """The control samples t0 + k plant_dt, k = 0, every, 2 every, ... < steps [s] (the Python
    loop's times to the last bit)."""
    return t0 + np.arange(0, steps, every) * plant_dt


def _result(robot: Robot, controller, schedule, plant, run, t_control, max_state, duration, seed, log=True):
    """The SimulationResult of a compiled run on the control grid ``t_control``; ``schedule`` None:
    the controller was called (its own log holds its rows), else its log is made from the
    schedule's samples."""
    from ..control.base import ControllerLog
    from .simulate import SimulationResult, _closed_loop_trajectory

    t, x, applied, acc = (np.array(m) for m in (run.t, run.x, run.applied, run.acceleration))
    status, message = "ok", f"simulated {duration:g} s"
    if run.diverged:
        status = "diverged"
        message = f"the state left |x| <= {max_state:g} (or became NaN) at t = {t[-1]:.6g} s"
    finite = np.all(np.isfinite(x), axis=1)
    t, x, applied, acc = t[finite], x[finite], applied[finite], acc[finite]
    samples = int(run.samples)
    measured, commanded = np.array(run.measured), np.array(run.commanded)
    t_control = t_control[:samples]
    rows = controller.log.rows() if schedule is None and hasattr(controller, "log") else []
    if schedule is not None and log and schedule.log_rows is not None:
        rows = schedule.log_rows(t_control, measured, commanded)
        controller.log = ControllerLog.of_rows(rows)
    return SimulationResult(
        trajectory=_closed_loop_trajectory(robot, plant, t, x, applied, acc),
        t=t,
        x=x,
        measured=measured,
        t_control=t_control,
        commanded=commanded,
        applied=applied,
        status=status,
        message=message,
        controller_log=list(rows),
        seed=seed,
    )


def simulate_compiled(
    robot: Robot,
    controller,
    x0: np.ndarray,
    t0: float,
    plant_dt: float,
    every: int,
    steps: int,
    perturbations: Perturbations,
    seed: int,
    max_state: float,
    duration: float,
):
    """One run of :func:`.simulate.simulate` (arguments checked there) in the C++ loop: a schedule
    of linear feedback entirely (``_core.run_linear_feedback_loop``), any other controller called
    from it once per control sample, ``controller(t, measured)`` (``_core.run_sampled_loop``:
    the same operations in the same order as the Python loop, so the runs are equal)."""
    from .._bridge import _extension
    from .simulate import _plant

    plant = _plant(robot, perturbations)
    x0 = np.asarray(x0, dtype=float)
    controller.reset(t0, x0.copy())
    t_control = control_times(t0, plant_dt, every, steps)
    schedule = controller.linear_schedule(t_control) if has_linear_schedule(controller) else None
    inputs = loop_inputs(robot, schedule, x0, t0, plant_dt, every, steps, perturbations, seed, max_state)
    if schedule is None:
        nu = robot.nu

        def law(t: float, measured: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(controller(t, measured), dtype=float).reshape(nu)

        run = _extension().run_sampled_loop(plant, inputs, law)  # the controller's errors pass as they are
    else:
        try:
            run = _extension().run_linear_feedback_loop(plant, inputs)
        except ValueError as exc:
            raise SimulationError(str(exc)) from None
    return _result(robot, controller, schedule, plant, run, t_control, max_state, duration, seed)


def simulate_batch(
    robot: Robot,
    controller,
    x0: np.ndarray,
    duration: float,
    *,
    plant_dt: float = 1e-3,
    control_dt: float | None = None,
    perturbations: Perturbations | Sequence[Perturbations] | None = None,
    seeds: Sequence[int] | np.ndarray = (0,),
    t0: float = 0.0,
    max_state: float = 1e4,
    workers: int = 1,
    log: bool = True,
) -> list:
    """Many runs of one study, the cases given as arrays: case i starts from ``x0[i]`` (or the
    one x0 (nx) for all), with ``perturbations[i]`` (or the one for all) and ``seeds[i]``.

    With a controller that is a schedule of linear feedback, the schedule is sampled once and all
    cases step in one compiled call (``_core.run_linear_feedback_batch``; each result equals
    :func:`.simulate.simulate` of its case to rounding); other controllers run case by case
    through the Python loop. The schedule is the controller's after ``reset(t0, x0[0])`` (the
    schedules of linear feedback do not depend on the start). Returns one SimulationResult per
    case (rk4 plant). ``workers``: threads the compiled cases spread over (each case on its own
    plant; the results do not depend on it). ``log=False`` leaves the results' controller logs
    empty: building them is most of the Python left per case (a row per control sample).
    """
    from .._bridge import _extension
    from .simulate import _plant, loop_grid, simulate

    seeds = np.atleast_1d(np.asarray(seeds)).astype(int)
    x0 = np.asarray(x0, dtype=float)
    shared = perturbations is None or isinstance(perturbations, Perturbations)
    cases = [] if shared else list(perturbations)
    n = max(len(seeds), len(x0) if x0.ndim == 2 else 1, 1 if shared else len(cases))
    if shared:
        cases = [perturbations or Perturbations()] * n
    x0s = np.tile(x0, (n, 1)) if x0.ndim == 1 else x0
    if len(seeds) == 1:
        seeds = np.repeat(seeds, n)
    if not (len(cases) == len(x0s) == len(seeds) == n):
        raise SimulationError(
            f"batch: x0 ({len(x0s)}), perturbations ({len(cases)}) and seeds ({len(seeds)}) give different "
            "numbers of cases"
        )
    every, steps = loop_grid(duration, plant_dt, control_dt)
    if not has_linear_schedule(controller):
        return [
            simulate(
                robot,
                controller,
                x,
                duration,
                plant_dt=plant_dt,
                control_dt=control_dt,
                perturbations=p,
                seed=int(s),
                t0=t0,
                max_state=max_state,
            )
            for x, p, s in zip(x0s, cases, seeds, strict=True)
        ]
    controller.reset(t0, x0s[0].copy())
    schedule = controller.linear_schedule(control_times(t0, plant_dt, every, steps))
    plants = [_plant(robot, p) for p in cases]
    inputs = [
        loop_inputs(robot, schedule, x, t0, plant_dt, every, steps, p, int(s), max_state)
        for x, p, s in zip(x0s, cases, seeds, strict=True)
    ]
    try:
        runs = _extension().run_linear_feedback_batch(plants, inputs, int(workers))
    except ValueError as exc:
        raise SimulationError(str(exc)) from None
    return [
        _result(robot, controller, schedule, plant, run, schedule.t, max_state, duration, int(s), log)
        for plant, run, s in zip(plants, runs, seeds, strict=True)
    ]
