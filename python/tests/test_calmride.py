"""The Python module against the CLI's files, analytic references and its error paths.

Run with PYTHONPATH=build/python python3 -m pytest python/tests (README's test command does).
"""
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import calmride

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "build" / "calmride"
TIMING = {"solve_time_s"}  # wall-clock fields, the only ones allowed to differ


def cli(*args):
    subprocess.run([str(CLI), "-q", *map(str, args)], check=True, stdout=subprocess.DEVNULL)


def without_timing(summary):
    summary = dict(summary)
    summary["solver"] = {k: v for k, v in summary["solver"].items() if k not in TIMING}
    return summary


def test_scenarios_and_routes():
    names = [s["name"] for s in calmride.scenarios()]
    assert "a12-exit" in names and "s-bend" in names
    route = calmride.load_scenario("s-bend").route()
    assert route.summary["stations"] == len(route.s) == len(route.v_max)
    assert route.s[0] == 0.0 and abs(route.s[-1] - route.length) < 1e-9
    assert np.all(route.y_min < route.y_max)


def test_opendrive_roads_by_file_road_and_lane():
    xodr = str(ROOT / "scenarios" / "data" / "exit-ramp.xodr")
    straight = calmride.load_scenario(xodr)
    assert abs(straight.route().length - 460.0) < 1e-6
    exit_ramp = calmride.load_scenario(xodr, road=["1", 4, "5"], lane=-2)
    assert exit_ramp.source.endswith("exit-ramp.xodr#road=1,4,5&lane=-2")
    assert abs(exit_ramp.route().length - calmride.load_scenario("exit-ramp").route().length) < 1e-9
    plan = calmride.plan(exit_ramp, objective="ma", weight=5)
    assert plan.converged and plan.summary["scenario_source"].endswith("#road=1,4,5&lane=-2")
    with pytest.raises(calmride.InputError, match="99"):
        calmride.load_scenario(xodr, road="1,99")


def test_plan_and_track_equal_the_cli_files(tmp_path):
    cli("plan", "--scenario", "s-bend", "--objective", "ma", "--weight", 2, "--out", tmp_path / "cli")
    cli("track", "--plan", tmp_path / "cli", "--controller", "lqr")
    plan = calmride.plan("s-bend", objective="ma", weight=2)
    plan.save(tmp_path / "py")
    assert (tmp_path / "py" / "plan.csv").read_bytes() == (tmp_path / "cli" / "plan.csv").read_bytes()
    # The CLI tracks the plan as written (plan.csv keeps 10 digits); so does load_plan.
    result = calmride.track(calmride.load_plan(tmp_path / "py"), controller="lqr")
    result.save(tmp_path / "py")
    for name in ("plan.csv", "achieved.csv", "wheels.csv", "vehicle.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # The in-memory plan at full precision drives the same to well within a millimetre.
    direct = calmride.track(plan, controller="lqr")
    assert np.max(np.abs(direct.achieved["x"] - result.achieved["x"])) < 1e-4
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert without_timing(plan.summary) == without_timing(cli_summary)
    assert result.feasibility == json.loads((tmp_path / "cli" / "feasibility.json").read_text())
    assert result.verdict == result.feasibility["verdict"]
    # The arrays are the files' columns at full precision, read-only.
    assert np.allclose(plan.v, np.loadtxt(tmp_path / "cli" / "plan.csv", delimiter=",", skiprows=1)[:, 7], rtol=1e-9)
    with pytest.raises(ValueError):
        plan.v[0] = 1.0
    assert set(result.achieved) >= {"t", "x", "y", "v", "ax", "ay", "az"}


def test_comfort_functions_against_analytic_references():
    # D_MA of a constant 1 m/s^2 for 10 s; sample times or step durations.
    assert calmride.comfort.d_ma(np.array([0.0, 4.0, 10.0]), np.array([1.0, 1.0]), np.zeros(2)) == pytest.approx(10.0)
    assert calmride.comfort.d_ma(np.array([4.0, 6.0]), np.zeros(2), np.array([1.0, -1.0])) == pytest.approx(10.0)
    # A sinusoid at the lateral band's centre frequency, where the normalised gain is 1:
    # D_MS -> amplitude^2 T / 2 (plus a small transient and tail).
    tau1, tau2 = 1 / (2 * np.pi * 0.0315), 1 / (2 * np.pi * 0.2)
    w = 1 / np.sqrt(tau1 * tau2)
    dt = np.full(60000, 0.01)
    t = np.arange(60000) * 0.01
    ay = np.sin(w * t)
    d_ms = calmride.comfort.d_ms(dt, np.zeros_like(ay), ay)
    assert d_ms == pytest.approx(600.0 / 2, rel=0.02)
    assert calmride.comfort.msdv(dt, np.zeros_like(ay), ay) == pytest.approx(np.sqrt(d_ms))
    # band_pass: the same filter, steady amplitude 1 at that frequency.
    out = calmride.comfort.band_pass(dt, ay, band_hz=(0.0315, 0.2))
    assert np.max(np.abs(out[-int(2 * np.pi / w / 0.01):])) == pytest.approx(1.0, rel=0.01)
    # MSI: 2 h of 0.234 g rms vertical oscillation at 0.2 Hz -> about 71 % (O'Hanlon & McCauley).
    t = np.arange(0, 7200.01, 0.01)
    f = np.zeros((len(t), 3))
    f[:, 2] = 9.80665 + 0.234 * 9.80665 * np.sqrt(2) * np.sin(2 * np.pi * 0.2 * t)
    msi = calmride.comfort.msi(t, f, np.zeros((len(t), 3)))
    assert msi["msi"][-1] == pytest.approx(71.0, abs=3.0)


def test_errors_are_python_exceptions_with_the_message(tmp_path):
    with pytest.raises(calmride.InputError, match="no-such-road"):
        calmride.load_scenario("no-such-road")
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "start": {"x": 0, "y": 0, "heading_deg": 0}, "segments": [{"type": "arc", "radius": -5, "angle_deg": 90}]}')
    with pytest.raises(calmride.InputError) as error:
        calmride.load_scenario(str(bad))
    assert "bad.json" in str(error.value) and isinstance(error.value, ValueError)
    assert error.value.source == str(bad)
    with pytest.raises(calmride.InputError, match="objective"):
        calmride.plan("s-bend", objective="zz", weight=1)
    with pytest.raises(calmride.InputError, match="weight"):
        calmride.plan("s-bend")
    with pytest.raises(calmride.InputError, match="tail_duration"):
        calmride.plan("s-bend", weight=1, options={"comfort": {"tail_duration": -1}})
    with pytest.raises(calmride.PlanningError, match="did not converge"):
        calmride.plan("s-bend", weight=1, solver={"max_iterations": 1})
    plan = calmride.plan("s-bend", weight=1)
    with pytest.raises(calmride.InputError, match="mass"):
        calmride.track(plan, vehicle={"mass": -1})
    with pytest.raises(calmride.InputError, match="controller"):
        calmride.track(plan, controller="mpcc")
    with pytest.raises(calmride.InputError, match="OpenDRIVE"):
        calmride.load_scenario("s-bend", road="1")
    with pytest.raises(calmride.InputError, match="t_or_dt"):
        calmride.comfort.d_ma(np.array([1.0]), np.array([1.0, 2.0, 3.0]), np.zeros(3))


def test_the_gil_is_released_while_planning():
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    thread = threading.Thread(target=count)
    thread.start()
    start = time.monotonic()
    calmride.plan("a12-exit", objective="ms", weight=1, mode="rh", tp=3, ts=0.2)  # long enough to count ticks
    elapsed = time.monotonic() - start
    done.set()
    thread.join()
    during = [t for t in ticks if start <= t <= start + elapsed]
    assert elapsed > 0.05
    assert len(during) > 0.3 * elapsed / 0.0011  # the other thread ran most of the time


def test_keyboard_interrupt_stops_a_render(tmp_path):
    calmride.plan("s-bend", objective="ma", weight=2).save(tmp_path / "run")
    # Python raises KeyboardInterrupt on SIGINT unless its parent ignored the
    # signal (a background job of a non-interactive shell does): handle it here.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            calmride.render(tmp_path / "run", frames_dir=tmp_path / "frames", width=320, height=180, fps=240)
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - start < 10.0
    assert not list((tmp_path / "frames").glob(".*.tmp"))


def test_evaluate_synth_log_plot_and_sweep(tmp_path):
    result = calmride.track(calmride.plan("roundabout", objective="ma", weight=2))
    result.save(tmp_path / "run")
    log = calmride.synth_log(tmp_path / "run", tmp_path / "drive.csv", seed=3)
    evaluation = calmride.evaluate(log, scenario="roundabout", out=tmp_path / "eval")
    assert evaluation["summary"]["d_ma"] == pytest.approx(result.feasibility["comfort"]["d_ma"]["achieved"], rel=0.1)
    assert len(evaluation["reconstructed"]["t"]) > 100
    figure = calmride.plot(tmp_path / "run", format="svg")
    assert Path(figure).name == "figure_motion.svg" and Path(figure).exists()
    results = calmride.sweep({"scenarios": ["s-bend"], "objectives": ["ms", "ma"], "weights": [1, 4]}, out=tmp_path / "sweep")
    assert len(results) == 4 and all(r["status"] == "ok" for r in results)
    with pytest.raises(calmride.InputError, match="scenarios"):
        calmride.sweep({"scenarios": ["no-such-road"], "weights": [1]}, out=tmp_path / "bad")


def test_no_leaks_over_many_calls():
    def rss_mb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

    for _ in range(20):  # warm up allocator pools and caches
        calmride.track(calmride.plan("urban-corner", objective="ma", weight=2))
    before = rss_mb()
    for _ in range(200):
        result = calmride.track(calmride.plan("urban-corner", objective="ma", weight=2))
        _ = result.achieved, result.feasibility, result.plan.summary
    assert rss_mb() - before < 20.0


def test_the_worked_example_runs_without_matplotlib(tmp_path):
    out = subprocess.run(["/usr/bin/python3", str(ROOT / "examples" / "python" / "ms_vs_ma.py"), str(tmp_path)],
                         check=True, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "build" / "python")}).stdout
    lines = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith(("ms ", "ma "))}
    assert float(lines["ms"][1]) == pytest.approx(69.0, abs=0.1) and float(lines["ma"][1]) == pytest.approx(69.0, abs=0.1)
    assert float(lines["ms"][2]) < float(lines["ma"][2])  # MS has the lower D_MS at equal time
    assert (tmp_path / "ms" / "feasibility.json").exists() and (tmp_path / "ma" / "achieved.csv").exists()


def test_render_backends_agree_and_bad_backend_is_a_value_error(tmp_path):
    calmride.plan("s-bend", objective="ma", weight=2).save(tmp_path / "run")
    pngs = {}
    for backend in ("egl", "osmesa"):
        stats = calmride.render(tmp_path / "run", frames_dir=tmp_path / backend, width=320, height=180,
                                start=3.0, end=3.0, gl_backend=backend)
        assert stats["backend"] == backend and stats["frames"] == 1
        pngs[backend] = (tmp_path / backend / "frame_000001.png").read_bytes()
    assert pngs["egl"] == pngs["osmesa"]
    with pytest.raises(ValueError, match="gl_backend"):
        calmride.render(tmp_path / "run", frames_dir=tmp_path / "x", gl_backend="vulkan")


def test_solver_choice_and_limits_through_the_options():
    ipopt = calmride.plan("s-bend", objective="ms", weight=1.5, mode="rh", tp=3, ts=0.2, solver={"name": "ipopt"})
    own = calmride.plan("s-bend", objective="ms", weight=1.5, mode="rh", tp=3, ts=0.2, solver={"name": "calmride"})
    default = calmride.plan("s-bend", objective="ms", weight=1.5, mode="rh", tp=3, ts=0.2)
    assert ipopt.summary["solver"]["name"] == "ipopt" and own.summary["solver"]["name"] == "calmride"
    assert default.summary["solver"]["name"] == "calmride" and np.array_equal(default.offset, own.offset)
    assert abs(own.summary["travel_time_s"] - ipopt.summary["travel_time_s"]) < 1e-3
    assert np.max(np.abs(own.offset - ipopt.offset)) < 1e-3
    limited = calmride.plan("s-bend", objective="ms", weight=1.5, solver={"name": "calmride"},
                            options={"constraints": {"max_accel": 1.2}})
    assert limited.summary["peak_a"] <= 1.2 + 1e-6
    with pytest.raises(ValueError, match="solver.name"):
        calmride.plan("s-bend", weight=1.5, solver={"name": "snopt"})


def test_drive_equals_the_cli_and_takes_external_planners(tmp_path):
    noise = {"estimation": {"position_noise": 0.02}}
    (tmp_path / "noise.json").write_text(json.dumps(noise))
    cli("drive", "--scenario", "urban-corner", "--weight", 3, "--deadline-ms", 1e9, "--disturbances", tmp_path / "noise.json",
        "--seed", 3, "--out", tmp_path / "cli")
    result = calmride.drive("urban-corner", weight=3, deadline_ms=1e9, disturbances=noise, seed=3)
    result.save(tmp_path / "py")
    for name in ("plan.csv", "achieved.csv", "wheels.csv", "feasibility.json", "vehicle.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert result.statistics["replans"] == len(result.replans) > 10
    assert result.verdict == result.feasibility["verdict"]
    assert result.executed.summary["mode"] == "drive"
    # Another process's planner, and one that crashes: PlanningError naming its exit status.
    planner = f"python3 {ROOT / 'examples' / 'planners' / 'lane_centre.py'}"
    external = calmride.drive("s-bend", planner_cmd=planner, deadline_ms=1e9)
    assert all(r["status"] == "ok" for r in external.replans)
    crash = f"python3 {ROOT / 'tests' / 'planners' / 'misbehaving.py'} --crash-at 3"
    with pytest.raises(calmride.PlanningError, match="exit code 3"):
        calmride.drive("s-bend", planner_cmd=crash)
    with pytest.raises(ValueError, match="friction_patches"):
        calmride.drive("s-bend", weight=1, disturbances={"friction_patches": [{"s_start": 5, "s_end": 1, "mu": 0.4}]})


def test_the_run_services_rules_hold_here_too(tmp_path):
    # One weight or one target time, as the CLI's --weight/--target-time (app::validate).
    for kwargs in ({}, {"weight": 2, "target_time": 30}):
        with pytest.raises(calmride.InputError, match="weight/target_time.*exactly one"):
            calmride.plan("urban-corner", **kwargs)
    with pytest.raises(calmride.InputError, match="weight/target_time"):
        calmride.drive("urban-corner")
    with pytest.raises(calmride.InputError, match="target_time"):
        calmride.drive("urban-corner", planner_cmd="true", target_time=30)
    # The planner in the loop plans for the car that drives (app::set_car): a 2.6 m car
    # on urban-corner's 3.25 m lane keeps within 1.625 - 1.3 - 0.2 = 0.125 m.
    wide = calmride.drive("urban-corner", weight=3, deadline_ms=1e9, vehicle={"body_width": 2.6})
    assert max(abs(y) for y in wide.executed.offset) <= 0.125 + 1e-6


def test_the_mpc_controller_through_python_and_sweeps(tmp_path):
    plan = calmride.plan("urban-corner", objective="ma", weight=3)
    mpc = calmride.track(plan, controller="mpc")
    solves = mpc.feasibility["closed_loop"]["controller_solves"]
    assert mpc.verdict == "feasible" and solves["fallbacks"] == 0 and solves["solves"] > 100
    assert "controller_solves" not in calmride.track(plan, controller="lqr").feasibility["closed_loop"]
    results = calmride.sweep({"scenarios": ["urban-corner"], "objectives": ["ma"], "weights": [3],
                              "track": {"controllers": ["mpc", "lqr"]}}, out=tmp_path / "sweep")
    assert [r["controller"] for r in results] == ["mpc", "lqr"]
    assert all(r["verdict"] == "feasible" for r in results)


def test_drive_timing_outside_its_range_is_an_input_error():
    # Issue 34 item 1: was a SIGSEGV that killed the interpreter.
    with pytest.raises(calmride.InputError, match="replan_period"):
        calmride.drive("s-bend", planner_cmd="true", replan_period=1e-4)
    with pytest.raises(calmride.InputError, match="deadline_ms"):
        calmride.drive("s-bend", weight=1, deadline_ms=float("nan"))


def test_array_and_motion_inputs_meet_the_clis_rules(tmp_path):
    # NaN in is an error naming the element, not NaN out.
    with pytest.raises(calmride.InputError) as e:
        calmride.comfort.d_ms(np.arange(4.0), np.array([0.0, np.nan, 0.0]), np.zeros(3))
    assert e.value.field == "ax[1]" and e.value.source == "python call"
    upright = np.array([[0.0, 0.0, 9.81]] * 3)
    # The 48 h of motion the CLI allows; a time that does not increase; a non-finite force.
    with pytest.raises(calmride.InputError, match="at most 48 h"):
        calmride.comfort.msi(np.array([0.0, 1e9, 2e9]), upright, np.zeros((3, 3)))
    with pytest.raises(calmride.InputError) as e:
        calmride.comfort.msi(np.array([0.0, 1.0, 1.0]), upright, np.zeros((3, 3)))
    assert e.value.field == "sample 2, column t"
    with pytest.raises(calmride.InputError, match="not a finite number"):
        calmride.comfort.msi(np.array([0.0, 1.0, 2.0]), np.where(upright > 0, np.inf, 0.0), np.zeros((3, 3)))
    # Receding-horizon options on an integral plan, as `calmride plan` refuses them.
    with pytest.raises(calmride.InputError, match="are for mode"):
        calmride.plan("s-bend", weight=2, tp=3)
    # Sensor noise no sensor has (inf wrote a log of +-inf).
    run = tmp_path / "run"
    plan = calmride.plan("s-bend", objective="ma", weight=2)
    plan.save(run)
    calmride.track(plan).save(run)
    with pytest.raises(calmride.InputError) as e:
        calmride.synth_log(run, tmp_path / "log.csv", imu_noise=float("inf"))
    assert e.value.field == "imu_noise"
    assert not (tmp_path / "log.csv").exists()


def test_fuzzed_python_arguments_give_results_or_input_errors():
    # 2000 seeded cases over the array functions and plan's arguments: a finite
    # result or calmride.InputError (a ValueError naming source and field), never
    # another exception, never NaN out.
    rng = np.random.default_rng(20261223)
    nasty = [np.nan, np.inf, -np.inf, -1.0, 0.0, 1e-300, 1e308, -1e308, 0.5, 2.0, 1e9]
    upright = np.array([0.0, 0.0, 9.81])
    outcomes = {"result": 0, "refused": 0}
    for case in range(2000):
        n = int(rng.integers(2, 40))
        ax, ay = rng.normal(0, 1, n), rng.normal(0, 1, n)
        t = np.cumsum(rng.uniform(0.01, 0.2, n + 1))
        if rng.random() < 0.6:
            (ax if rng.random() < 0.5 else t)[int(rng.integers(0, n))] = nasty[int(rng.integers(0, len(nasty)))]
        kind = case % 5
        try:
            if kind == 0:
                value = calmride.comfort.d_ms(t, ax, ay)
            elif kind == 1:
                value = calmride.comfort.msdv_iso_wf(np.diff(t), ax, ay)
            elif kind == 2:
                value = calmride.comfort.band_pass(np.diff(t), ax, (0.08, 0.35))
            elif kind == 3:
                force = np.tile(upright, (n + 1, 1)) + np.pad(np.column_stack([ax, ay, np.zeros(n)]), ((0, 1), (0, 0)))
                value = calmride.comfort.msi(t, force, np.zeros((n + 1, 3)), laps=int(rng.choice([1, 2, 0, 10 ** 6])))["msi"]
            else:
                weight = float(rng.choice([2.0, -1.0, 0.0, np.nan, np.inf, 1e300]))
                mode = str(rng.choice(["integral", "rh", "bogus"]))
                extra = {"tp": float(rng.choice([3.0, -1.0, np.nan])), "ts": 0.5} if rng.random() < 0.5 else {}
                if weight == 2.0 and mode != "bogus" and not extra and rng.random() < 0.7:
                    weight = -1.0  # keep most cases to validation: a solve is 100 times slower
                value = calmride.plan("s-bend", weight=weight, mode=mode, **extra).summary["d_ms"]
            assert np.all(np.isfinite(value)), (case, value)
            outcomes["result"] += 1
        except calmride.InputError as e:
            assert e.source and isinstance(e.field, str), case
            outcomes["refused"] += 1
    assert outcomes["result"] > 200 and outcomes["refused"] > 200, outcomes


def test_hardening_rules_hold_for_python_too(tmp_path):
    # A billion-run grid is refused before it is expanded, saying how many.
    start = time.monotonic()
    with pytest.raises(calmride.InputError, match="1000000000 runs"):
        calmride.sweep({"modes": ["drive"], "preview": [[3 + 0.001 * i, 0.2] for i in range(1000)],
                        "weights": list(range(1, 1001)), "seeds": list(range(1000))}, tmp_path / "sweep")
    assert time.monotonic() - start < 10.0
    # Estimation errors no estimate has, as `calmride drive --disturbances` refuses them.
    with pytest.raises(calmride.InputError) as e:
        calmride.drive("s-bend", weight=2, disturbances={"estimation": {"position_bias_x": 1e160}})
    assert e.value.field == "estimation.position_bias_x"
    # An OpenDRIVE bank no road has, as the CLI refuses it.
    ramp = (Path(__file__).resolve().parents[2] / "scenarios" / "data" / "exit-ramp.xodr").read_text()
    first = ramp.index('<superelevation s="')
    start_a = ramp.index('a="', first) + 3
    (tmp_path / "banked.xodr").write_text(ramp[:start_a] + "1e300" + ramp[ramp.index('"', start_a):])
    # The road that has it (4, the exit ramp) is refused where a route needs it; the
    # file's other roads still load.
    with pytest.raises(calmride.InputError, match="bank angle.*the route needs road 4"):
        calmride.load_scenario(str(tmp_path / "banked.xodr"), road=["1", 4, "5"], lane=-2)
    assert calmride.load_scenario(str(tmp_path / "banked.xodr"), road="1").route().length > 0


def test_load_trajectory_gives_the_plan_track_trajectory_writes(tmp_path):
    example = ROOT / "examples" / "trajectories" / "a12-exit-ma62.csv"
    plan = calmride.load_trajectory(example, "a12-exit")
    assert plan.summary["mode"] == "external" and plan.summary["scenario"] == "a12-exit"
    cli = subprocess.run([str(CLI), "-q", "track", "--trajectory", str(example), "--scenario", "a12-exit",
                          "--out", str(tmp_path / "cli")], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    assert plan.summary["d_ma"] == pytest.approx(json.loads((tmp_path / "cli" / "summary.json").read_text())["d_ma"])
    by_object = calmride.load_trajectory(example, calmride.load_scenario("a12-exit"))
    assert by_object.summary["d_ma"] == plan.summary["d_ma"]
    assert calmride.track(plan).verdict == "feasible"
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,0,0\n0,1,0\n")
    with pytest.raises(calmride.InputError, match="row 3, column t"):
        calmride.load_trajectory(bad, "a12-exit")


def test_commonroad_scenarios_and_solutions_load_as_on_the_command_line(tmp_path):
    example = ROOT / "examples" / "commonroad" / "ZAM_Calmride-1_1_T-1.xml"
    lanker = ROOT / "tests" / "data" / "commonroad" / "USA_Lanker-1_1_T-1.xml"
    scenario = calmride.load_scenario(str(example))  # the planning problem: start, speed and goal
    route = scenario.route()
    assert route.length == pytest.approx(170.0, abs=0.1)
    chain = calmride.load_scenario(str(lanker) + "#lanelet=3419,3432,3440,3667,3666,3489")
    assert chain.route().length == pytest.approx(121.7, abs=0.1)
    by_keyword = calmride.load_scenario(str(lanker), lanelet=[3419, 3432, 3440, 3667, 3666, 3489])
    assert by_keyword.route().length == chain.route().length and by_keyword.source == chain.source
    assert calmride.load_scenario(str(example), planning_problem=1).route().length == route.length
    with pytest.raises(calmride.InputError, match="names no planning problem"):
        calmride.load_scenario(str(example), planning_problem="9")
    wide = calmride.load_scenario(str(lanker), lanelet="3419,3432,3440,3667,3666,3489", centre_band=0.15)
    assert wide.source.endswith("&band=0.15") and wide.route().length != chain.route().length
    with pytest.raises(calmride.InputError, match="centre-band"):
        calmride.load_scenario(str(lanker), lanelet="3419", centre_band=0)
    with pytest.raises(calmride.InputError, match="no planning problem"):
        calmride.load_scenario(str(lanker)).route()
    solution = ROOT / "examples" / "trajectories" / "solution_KS2_SM1_DEU_Ibbenbueren-10_2_T-1_2020a.xml"
    with pytest.raises(calmride.InputError, match="--time-step"):
        calmride.load_trajectory(solution, "a12-exit")


class _CdrWriter:
    """Little-endian CDR, written here independently of the converter's reader."""

    def __init__(self):
        self.body = bytearray()

    def _put(self, fmt, size, value):
        self.body += b"\0" * ((-len(self.body)) % size)
        self.body += __import__("struct").pack("<" + fmt, value)

    def u32(self, v): self._put("I", 4, v)
    def i32(self, v): self._put("i", 4, v)
    def f32(self, v): self._put("f", 4, v)
    def f64(self, v): self._put("d", 8, v)

    def string(self, s):
        self.u32(len(s) + 1)
        self.body += s.encode() + b"\0"

    def pose(self, x, y, yaw):
        for v in (x, y, 0.0, 0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)):
            self.f64(v)

    def data(self):
        return b"\x00\x01\x00\x00" + bytes(self.body)


def _bag(path, topics):
    import sqlite3
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT)")
    db.execute("CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB)")
    for i, (name, kind, blobs) in enumerate(topics, 1):
        db.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr')", (i, name, kind))
        for k, blob in enumerate(blobs):
            db.execute("INSERT INTO messages(topic_id, timestamp, data) VALUES (?, ?, ?)", (i, k, blob))
    db.commit()


def test_rosbag_odometry_and_autoware_trajectories_become_the_trajectory_csv(tmp_path):
    odometry = []
    for k in range(5):  # 10 m/s heading 30 degrees, one message a 0.1 s
        w = _CdrWriter()
        w.i32(100), w.u32(k * 100_000_000), w.string("map"), w.string("base_link")
        w.pose(np.cos(np.pi / 6) * k, np.sin(np.pi / 6) * k, np.pi / 6)
        for _ in range(36): w.f64(0.0)
        w.f64(10.0), w.f64(0.0), w.f64(0.0)
        odometry.append(w.data())
    w = _CdrWriter()
    w.i32(5), w.u32(0), w.string("map"), w.u32(3)
    for k in range(3):
        w.i32(0), w.u32(k * 500_000_000), w.pose(2.0 * k, 1.0, 0.0), w.f32(4.0)
        for _ in range(5): w.f32(0.0)
    _bag(tmp_path / "b.db3", [("/odom", "nav_msgs/msg/Odometry", odometry),
                              ("/plan", "autoware_auto_planning_msgs/msg/Trajectory", [w.data()])])
    script = ROOT / "examples" / "trajectories" / "rosbag_to_csv.py"

    def convert(*args):
        return subprocess.run(["python3", str(script), str(tmp_path / "b.db3"), *args], capture_output=True, text=True)

    odom = convert("--topic", "/odom")
    assert odom.returncode == 0, odom.stderr
    rows = [list(map(float, line.split(","))) for line in odom.stdout.splitlines()[1:]]
    assert odom.stdout.startswith("t,x,y,v,heading\n") and len(rows) == 5
    assert rows[4] == pytest.approx([100.4, 4 * np.cos(np.pi / 6), 2.0, 10.0, np.pi / 6])
    plan = convert("--topic", "/plan")
    assert plan.returncode == 0, plan.stderr
    points = np.array([list(map(float, line.split(","))) for line in plan.stdout.splitlines()[1:]])
    assert points == pytest.approx(np.array([[0.0, 0.0, 1.0, 4.0, 0.0], [0.5, 2.0, 1.0, 4.0, 0.0],
                                             [1.0, 4.0, 1.0, 4.0, 0.0]]))
    missing = convert("--topic", "/nope")
    assert missing.returncode != 0 and "no topic /nope (topics: /odom, /plan)" in missing.stderr
    # Corrupt CDR (cut short) is a one-line error, no traceback; a path with '#' or '?' is read, not created.
    _bag(tmp_path / "cut.db3", [("/odom", "nav_msgs/msg/Odometry", [odometry[0][:20]])])
    cut = subprocess.run(["python3", str(script), str(tmp_path / "cut.db3"), "--topic", "/odom"],
                         capture_output=True, text=True)
    assert cut.returncode != 0 and "not valid CDR" in cut.stderr and "Traceback" not in cut.stderr
    odd = tmp_path / "a#b?c.db3"
    (tmp_path / "b.db3").rename(odd)
    read = subprocess.run(["python3", str(script), str(odd), "--topic", "/odom"], capture_output=True, text=True)
    assert read.returncode == 0, read.stderr
    assert not (tmp_path / "a").exists()
    absent = subprocess.run(["python3", str(script), str(tmp_path / "none.db3"), "--topic", "/odom"],
                            capture_output=True, text=True)
    assert absent.returncode != 0 and "no such file" in absent.stderr and not (tmp_path / "none.db3").exists()


def test_a_benchmark_solution_is_judged_in_its_world(tmp_path):
    data = ROOT / "tests" / "data" / "commonroad"
    drive = calmride.track(trajectory=data / "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml",
                           scenario=str(data / "DEU_Guetersloh-36_1_T-1.xml"))
    f = drive.feasibility
    assert f["road_users"]["count"] == 5
    assert f["road_users"]["planned"]["collision"] is None and f["road_users"]["achieved"]["collision"] is None
    assert f["road_users"]["planned"]["min_distance_m"] > 0.3
    assert f["road"]["planned_outside_s"] == 0.0 and f["road"]["achieved_outside_s"] == 0.0
    assert f["goal"]["planned_reached"] and f["goal"]["achieved_reached"]
    assert f["start"]["matches"]
    drive.save(tmp_path / "run")
    assert (tmp_path / "run" / "lane.csv").exists()
    assert calmride.load_plan(tmp_path / "run").summary["scenario_source"] == str(tmp_path / "run" / "lane.csv")
    # Without a world: no world blocks.
    alone = calmride.track(trajectory=data / "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml", time_step=0.1)
    assert "road_users" not in alone.feasibility


def test_bad_python_arguments_are_input_errors_naming_them(tmp_path):
    lanker = str(ROOT / "tests" / "data" / "commonroad" / "USA_Lanker-1_1_T-1.xml")
    example = ROOT / "examples" / "trajectories" / "a12-exit-ma62.csv"
    for kwargs, name in [({"lane": 2**70}, "lane"), ({"lane": -0.5}, "lane"), ({"lane": True}, "lane"),
                         ({"lanelet": "\udcff"}, "lanelet"), ({"lanelet": b"1"}, "lanelet"),
                         ({"planning_problem": "\udcff"}, "planning_problem")]:
        with pytest.raises(calmride.InputError, match=name):
            calmride.load_scenario(lanker, **kwargs)
    with pytest.raises(calmride.InputError, match="NUL"):
        calmride.load_scenario(lanker + "\0junk")
    with pytest.raises(calmride.InputError, match="scenario"):
        calmride.load_trajectory(example, 5)
    with pytest.raises(calmride.InputError, match="NUL"):
        calmride.track(trajectory=str(example) + "\0x", scenario="a12-exit")
