"""Campaigns on a real Dask LocalCluster of worker processes: the example spec, resume after an
interruption, a worker process killed in the middle, failed runs recorded, the command line."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import time

import dask
import pandas as pd
import pytest
from distributed import Client, LocalCluster

from vsensor.cli import main
from vsensor.cosim.campaign import example_spec_path, load_spec, replay_run, run_campaign, summarise_campaign
from vsensor.cosim.campaign.design import design
from vsensor.cosim.campaign.executor import LOCAL_CONFIG
from vsensor.cosim.campaign.spec import FAULT_TYPES, SpecError, choices, parse_spec
from vsensor.cosim.campaign.store import StoreError, load_table
from vsensor.cosim.enums import FaultType, cli_choices

LOOP = ("VehiclePlant", "Driver", "EspController", "SkyhookController", "FaultInjector")
DEG = 3.141592653589793 / 180.0


@pytest.fixture(scope="module")
def fmus(fmu_dir, fmu_path, tmp_path_factory):
    """The loop's FMUs alone in a folder (what the workers receive)."""
    out = tmp_path_factory.mktemp("loop_fmus")
    for name in LOOP:
        (out / f"{name}.fmu").write_bytes(fmu_path(name).read_bytes())
    return out


@pytest.fixture(scope="module")
def cluster():
    with dask.config.set(LOCAL_CONFIG):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
            yield c


@pytest.fixture
def client(cluster):
    with Client(cluster, set_as_default=False) as c:
        yield c


def small_spec(**factors) -> dict:
    base = {"fault_type": ["none", "offset", "stuck-value"], "fault_magnitude": [10 * DEG],
            "fault_onset": [1.5], "manoeuvre": ["sine-with-dwell", "straight"], "mu": [1.0, 0.6],
            "yaw_rate_source": ["auto"], "virtual_sensor": ["truth"]}
    return {"name": "small", "duration": 4.0, "factors": {**base, **factors}}


# -- spec and design ------------------------------------------------------------------------------

def test_the_example_spec_loads_and_its_rows_cover_the_factors():
    spec = load_spec(example_spec_path())
    rows = design(spec)
    assert len(rows) == 228                        # 1 fault-free + 9 faults x 2 onsets, x 3 x 2 x 2
    assert len({r.run_id for r in rows}) == len(rows)
    seen = {k: {r.factors[k] for r in rows} for k in ("fault_type", "manoeuvre", "mu", "vehicle")}
    assert seen["manoeuvre"] == {"straight", "sine-with-dwell", "lane-change"}
    assert seen["vehicle"] == {"nominal", "loaded"} and seen["mu"] == {1.0, 0.5}
    assert {r.factors["fault_magnitude"] for r in rows if r.factors["fault_type"] == "gain"} == {0.5, -1.0}
    assert all(r.factors["fault_onset"] == 0.0 for r in rows if r.factors["fault_type"] == "none")


def test_fault_types_come_from_the_fault_injector_enumeration():
    assert choices("fault_type") == tuple(cli_choices(FaultType))
    assert set(FAULT_TYPES) >= {"none", "stuck-value", "offset", "drift", "noise"}


def test_a_latin_hypercube_is_reproducible_and_stays_in_its_ranges():
    data = {"name": "lhs", "design": {"kind": "lhs", "samples": 40, "seed": 7},
            "factors": {"fault_type": ["offset", "drift"], "fault_onset": {"min": 0.5, "max": 3.0},
                        "mu": {"min": 0.3, "max": 1.0}, "mass": {"min": 1200.0, "max": 1700.0},
                        "manoeuvre": ["straight", "step-steer"]},
            "fault_magnitudes": {"drift": [0.02, 0.04]}}
    a, b = design(parse_spec(data)), design(parse_spec(data))
    assert [r.factors for r in a] == [r.factors for r in b] and len(a) == 40
    assert all(0.5 <= r.factors["fault_onset"] <= 3.0 and 0.3 <= r.factors["mu"] <= 1.0 for r in a)
    # a Latin hypercube: one sample in each of the 40 strata of every continuous factor
    assert sorted(int((r.factors["mu"] - 0.3) / 0.7 * 40) for r in a) == list(range(40))
    assert {r.factors["fault_magnitude"] for r in a if r.factors["fault_type"] == "drift"} <= {0.02, 0.04}
    other = design(parse_spec({**data, "design": {"kind": "lhs", "samples": 40, "seed": 8}}))
    assert [r.factors for r in other] != [r.factors for r in a]


@pytest.mark.parametrize("data, words", [
    ({"name": "x", "factors": {"fault_kind": ["none"]}}, "unknown 'fault_kind'"),
    ({"name": "x", "factors": {"fault_type": ["stuck"]}}, "factors.fault_type[0]"),
    ({"name": "x", "factors": {"mu": {"min": 0.3, "max": 1.0}}}, "needs design.kind"),
    ({"name": "x", "factors": {"vehicle": ["heavy"]}}, "not one of nominal"),
    ({"name": "x", "vehicles": {"heavy": {"mass": -5.0}}}, "vehicles.heavy.mass"),
    ({"factors": {}}, "name"),
])
def test_a_bad_spec_is_refused_naming_the_entry(data, words):
    with pytest.raises(SpecError) as err:
        parse_spec(data, "spec.toml")
    assert words in str(err.value)


# -- on the cluster -------------------------------------------------------------------------------

def test_rows_of_the_example_spec_on_a_local_cluster(fmus, cluster, tmp_path):
    spec = load_spec(example_spec_path())
    picked = {"none", "offset", "stuck-value"}
    sub = dataclasses.replace(spec, factors={**spec.factors, "fault_type": tuple(sorted(picked)),
                                             "vehicle": ("loaded",), "mu": (1.0,)})
    done = run_campaign(sub, tmp_path / "c", fmus, scheduler=cluster.scheduler_address, progress=False)
    table = load_table(tmp_path / "c")
    assert done.ran == len(table) == len(design(sub)) and done.failed == 0
    assert (table["status"] == "done").all()
    free = table[table["fault_type"] == "none"]
    assert len(free) == 3 and not free["false_alarm"].any()        # no false alarm without a fault
    # the 10 deg/s offset is detected in the sine with dwell and the lane change, at both onsets
    steer = table[(table["fault_type"] == "offset") & (table["manoeuvre"] != "straight")
                  & (table["fault_magnitude"] > 9 * DEG)]
    assert len(steer) == 4 and steer["detected"].all()
    # within the criterion, except an offset that starts in the sine with dwell's high-ay dwell, where
    # neither physical monitor reference is trusted (stability braking, |ay| > 7.5 m/s2): found after it
    dwell = (steer["manoeuvre"] == "sine-with-dwell") & (steer["fault_onset"] > 1.5)
    assert (steer.loc[~dwell, "detection_time"] <= spec.criteria.detection_time_max).all()
    assert (steer.loc[dwell, "detection_time"] <= 3.0).all()
    assert (table["vehicle"] == "loaded").all()
    summary = summarise_campaign(tmp_path / "c")
    assert set(summary.by_factor["factor"]) >= {"fault_type", "fault_onset", "manoeuvre"}
    assert summary.plots["pass_rate"].is_file() and summary.plots["detection_time"].is_file()
    traces = pd.read_parquet(next((tmp_path / "c" / "traces").glob("*.parquet")))
    assert {"time", "esp.sensor_fault", "esp.limp_home", "plant.yaw_rate"} <= set(traces.columns)
    # a run again from its row and the campaign's spec alone, on fresh instances: the same figures
    run = steer.iloc[0]
    full, again = replay_run(tmp_path / "c", run["run_id"], fmus)
    # the loaded variant's wheel radius reached the plant (its effective radius at the static load)
    assert abs(full["plant.effective_rolling_radius_fl"].iloc[0] - 0.305) < 2e-3
    for key, value in again.items():
        assert pd.isna(value) and pd.isna(run[key]) or value == run[key], key
    mine = pd.read_parquet(tmp_path / "c" / "traces" / f"{run['run_id']}.parquet")
    pd.testing.assert_frame_equal(mine, full[mine.columns.tolist()], check_like=True)


class Interrupt(Exception):
    pass


def test_resume_after_an_interruption_gives_the_table_of_an_uninterrupted_campaign(fmus, client, tmp_path):
    spec = parse_spec(small_spec())
    run_campaign(spec, tmp_path / "whole", fmus, client=client, progress=False)
    count = 0

    def stop_after_four(outcome) -> None:
        nonlocal count
        count += 1
        if count == 4:
            raise Interrupt
    with pytest.raises(Interrupt):
        run_campaign(spec, tmp_path / "cut", fmus, client=client, progress=False, on_outcome=stop_after_four)
    assert len(list((tmp_path / "cut" / "runs").glob("*.parquet"))) == 4
    with pytest.raises(StoreError, match="--resume"):
        run_campaign(spec, tmp_path / "cut", fmus, client=client, progress=False)
    again = run_campaign(spec, tmp_path / "cut", fmus, client=client, progress=False, resume=True)
    assert again.skipped == 4 and again.ran == again.total - 4
    pd.testing.assert_frame_equal(load_table(tmp_path / "cut"), load_table(tmp_path / "whole"))
    index = json.loads((tmp_path / "cut" / "index.json").read_text())
    assert len(index["runs"]) == again.total
    # each worker extracted and instantiated each FMU once over all its runs (fmi2Reset between)
    assert {(e["extractions"], e["instantiations"]) for e in index["runs"].values()} == {(len(LOOP), len(LOOP))}
    assert len({e["worker"] for e in index["runs"].values()}) >= 2
    # a resume with another spec is refused
    with pytest.raises(StoreError, match="another spec"):
        run_campaign(parse_spec(small_spec(mu=[0.8])), tmp_path / "cut", fmus, client=client, resume=True)


def test_a_worker_process_killed_in_the_middle(fmus, client, tmp_path):
    spec = parse_spec(small_spec(mu=[1.0, 0.8, 0.6]))
    pids = client.run(os.getpid)
    killed: list[int] = []

    def kill_one(outcome) -> None:
        if len(killed) == 0:
            victim = next(iter(pids.values()))
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)
    done = run_campaign(spec, tmp_path / "k", fmus, client=client, progress=False, on_outcome=kill_one)
    table = load_table(tmp_path / "k")
    assert killed and len(table) == done.total == len(design(spec))
    assert table["run_id"].tolist() == [r.run_id for r in design(spec)]
    # every run has its outcome: done, or failed with the reason
    assert ((table["status"] == "done") | (table["reason"].str.len() > 0)).all()
    print(f"killed worker pid {killed[0]} after the first run; {done.total} runs, {done.failed} failed: "
          + "; ".join(table.loc[table["status"] != "done", "reason"]))
    for _ in range(60):                        # the nanny starts a fresh process
        if len(client.run(os.getpid)) == 2:
            break
        time.sleep(0.5)
    assert killed[0] not in client.run(os.getpid).values()


def test_failing_runs_are_recorded_and_the_campaign_goes_on(fmus, client, tmp_path):
    data = small_spec(fault_type=["none", "nan"], manoeuvre=["straight"], mu=[1.0], vehicle=["nominal", "broken"])
    data["vehicles"] = {"broken": {"plant": {"wheelbase": -1.0}}}        # refused by the plant's range check
    done = run_campaign(parse_spec(data), tmp_path / "f", fmus, client=client, progress=False)
    table = load_table(tmp_path / "f").set_index(["fault_type", "vehicle"])
    assert done.total == 4 and done.failed == 2                        # both runs of the broken vehicle
    assert table.loc[("none", "nominal"), "status"] == "done"
    assert "FMU error" in table.loc[("none", "broken"), "reason"]
    assert "wheelbase" in table.loc[("none", "broken"), "reason"]
    # a NaN on the sensor arrives as a signal qualifier with the last valid value (as on a bus): the
    # run goes on and the monitor detects it
    assert table.loc[("nan", "nominal"), "status"] == "done" and bool(table.loc[("nan", "nominal"), "detected"])
    slow = parse_spec({**small_spec(fault_type=["none"], manoeuvre=["straight"], mu=[1.0]), "timeout": 1e-3})
    done = run_campaign(slow, tmp_path / "t", fmus, client=client, progress=False)
    t = load_table(tmp_path / "t")
    assert done.failed == 1 and t["reason"].iloc[0].startswith("timeout")
    assert (tmp_path / "t" / "traces" / f"{t['run_id'].iloc[0]}.parquet").is_file()   # the rows computed


def test_the_command_line_on_its_own_local_cluster(fmus, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('name = "cli"\nduration = 3.0\n[factors]\nfault_type = ["none", "offset"]\n'
                    'fault_magnitude = [0.17]\nfault_onset = [1.0]\nyaw_rate_source = ["auto"]\n'
                    'virtual_sensor = ["truth"]\nmanoeuvre = ["step-steer"]\n')
    args = ["campaign", str(spec), "--out", str(tmp_path / "out"), "--fmus", str(fmus), "--workers", "2"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "campaign cli: 2 runs (0 finished before, 2 run now, 0 of them failed)" in text
    assert main(args) == 2                          # the folder holds a campaign: --resume needed
    assert main([*args, "--resume"]) == 0
    assert "2 finished before, 0 run now" in capsys.readouterr().out
    assert main(["campaign", str(tmp_path / "none.toml"), "--out", str(tmp_path / "x")]) == 2
