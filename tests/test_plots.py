"""Plots a reader understands without the command line: titles, quantities, spans, marks, cones."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from vsensor.cosim import plots
from vsensor.cosim.metrics.iso3888 import iso3888_2_course
from vsensor.cosim.run_scenario import plot_context, run_scenario
from vsensor.cosim.scenarios import manoeuvres
from vsensor.cosim.scenarios.catalog import RunOptions
from vsensor.cosim.vehicle import Fault, FaultType, SkyhookMode, VehicleSetup, YawRateSource


def _handling_log(n: int = 201, **columns: np.ndarray) -> pd.DataFrame:
    t = np.linspace(0.0, 2.0, n)
    df = pd.DataFrame({"time": t, "driver.steering_wheel_angle": 0.5 * np.sin(3 * t), "plant.yaw_rate": 0.2 * np.sin(3 * t),
                       "plant.ay": 4.0 * np.sin(3 * t), "plant.sideslip": 0.01 * np.sin(3 * t),
                       **{f"esp.brake_torque_{c}": np.zeros(n) for c in ("fl", "fr", "rl", "rr")}})
    for name, values in columns.items():
        df[name] = values
    return df


def _axis(fig, quantity: plots.Quantity):
    (ax,) = [a for a in fig.axes if a.get_ylabel() == quantity.label]
    return ax


def test_every_panel_names_its_quantity_and_unit():
    fig = plots.handling_figure(_handling_log(), "a run")
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels == [q.label for q in (plots.STEERING, plots.YAW_RATE, plots.LATERAL_ACCELERATION,
                                        plots.SIDESLIP, plots.BRAKE_TORQUE)]
    assert all(" [" in lab and lab.split(" [")[0] for lab in labels)
    assert fig.axes[-1].get_xlabel() == "time [s]"
    ride = plots.ride_figure(pd.DataFrame({"time": [0.0, 1.0], "plant.heave_velocity": [0.0, 0.1]}), "ride")
    assert "heave velocity [m/s]" in [a.get_ylabel() for a in ride.axes]


def test_floating_point_dust_does_not_set_the_scale():
    """A brake torque of 6e-7 N.m at t = 0 (and zero after) is a flat line at zero on a 100 N.m span."""
    n = 201
    dust = np.zeros(n)
    dust[0] = 6e-7
    fig = plots.handling_figure(_handling_log(n, **{"esp.brake_torque_fl": dust}), "a run")
    lo, hi = _axis(fig, plots.BRAKE_TORQUE).get_ylim()
    assert lo <= 0.0 and hi - lo >= plots.BRAKE_TORQUE.min_span
    # a real signal keeps its own range
    fig = plots.handling_figure(_handling_log(n, **{"esp.brake_torque_fl": np.linspace(0, 1500, n)}), "a run")
    lo, hi = _axis(fig, plots.BRAKE_TORQUE).get_ylim()
    assert 1500 < hi < 1700 and -100 < lo <= 0


def test_sideslip_is_in_degrees_and_unwrapped_through_a_spin():
    n = 201
    beta = np.linspace(150, 210, n)                           # deg, through 180: atan2 wraps to -150
    wrapped = np.angle(np.exp(1j * np.radians(beta)))
    fig = plots.handling_figure(_handling_log(n, **{"plant.sideslip": wrapped}), "a spin")
    (line,) = _axis(fig, plots.SIDESLIP).get_lines()
    np.testing.assert_allclose(line.get_ydata(), beta, atol=1e-9)


def test_title_tells_runs_apart():
    scn = manoeuvres.sine_with_dwell(0.4, 6.5)
    off = plots.run_conditions(VehicleSetup(esp_enabled=False), scn)
    on = plots.run_conditions(VehicleSetup(), scn)
    auto = plots.run_conditions(VehicleSetup(yaw_rate_source=YawRateSource.AUTO, virtual_sensors="truth",
                                             faults=(Fault("esp.yaw_rate_sensor", FaultType.STUCK_VALUE, 1.2),)), scn)
    assert off.startswith("ESP off") and on.startswith("ESP on (yaw rate from the sensor)")
    assert "virtual sensor on a fault" in auto and "fault on esp.yaw_rate_sensor" in auto and "1.2 s" in auto
    assert "80 km/h" in on and "level road" in on
    ride_c = plots.run_conditions(VehicleSetup(), manoeuvres.ride("C", 80 / 3.6, duration=2.0))
    sky_b = plots.run_conditions(VehicleSetup(skyhook_mode=SkyhookMode.ACCELEROMETERS),
                                 manoeuvres.ride("B", 100 / 3.6, duration=2.0))
    assert "passive dampers" in ride_c and "class C" in ride_c and "80 km/h" in ride_c
    assert "skyhook on the five accelerometers" in sky_b and "class B" in sky_b and "100 km/h" in sky_b
    fig = plots.handling_figure(_handling_log(), plots.PlotContext(scn.description, off))
    assert scn.description in fig._suptitle.get_text() and "ESP off" in fig._suptitle.get_text()


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path):
    for name in ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector"):
        fmu_path(name)
    return fmu_dir


def test_sine_with_dwell_plot_marks_the_fmvss_126_events(fmus, tmp_path):
    setup = VehicleSetup()
    run = run_scenario("sine-with-dwell", RunOptions(A_deg=22.7), setup, fmus, tmp_path)
    assert run.files["plot"].stat().st_size > 10_000
    res = run.metrics["result"]
    fig = plots.handling_figure(run.results, plot_context(run.scenario, setup, res))
    gids = {ln.get_gid(): ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid()}
    for label, time in (("BOS", res["bos"]), ("COS", res["cos"])):
        assert gids[f"mark:{label}"].get_xdata()[0] == pytest.approx(time)
    r1000 = [g for g in gids if g.startswith("mark:COS + 1.000 s")]
    r1750 = [g for g in gids if g.startswith("mark:COS + 1.750 s")]
    assert len(r1000) == 1 and f"{100 * res['ratio_1000']:.1f} %" in r1000[0]
    assert len(r1750) == 1 and gids[r1750[0]].get_xdata()[0] == pytest.approx(res["cos"] + 1.75)
    peak = gids["point:first peak"]
    assert peak.get_ydata()[0] == pytest.approx(np.degrees(res["peak_yaw_rate"]))
    title = fig._suptitle.get_text()
    assert "ESP on" in title and ("passed" in title) == res["passed"] and "limit 35 %" in title


def test_lane_change_plot_draws_the_cones(fmus, tmp_path):
    setup = VehicleSetup()
    run = run_scenario("lane-change", RunOptions(), setup, fmus, tmp_path)
    ctx = plot_context(run.scenario, setup, run.metrics["result"])
    course = iso3888_2_course(1.75, 30.0)
    assert ctx.course == course
    fig = plots.handling_figure(run.results, ctx)
    plan = fig.axes[0]
    (cones,) = [ln for ln in plan.get_lines() if ln.get_gid() == "cones"]
    xy = np.column_stack([cones.get_xdata(), cones.get_ydata()])
    np.testing.assert_allclose(xy, plots.cone_positions(course))
    for g in course.gates:   # cones at both ends of both edges of every lane
        for corner in ((g.x_start, g.right), (g.x_start, g.left), (g.x_end, g.right), (g.x_end, g.left)):
            assert np.min(np.hypot(*(xy - corner).T)) < 1e-9
    verdict = "no cone touched" if not run.metrics["result"]["hit"] else "cones touched"
    assert verdict in plan.get_title(loc="left")
