"""Export: CSV and JSON written chunk by chunk carry exactly the plan's samples at the verification times."""

import io
import json

import numpy as np
import pytest

from merging_core import plan_export
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model


@pytest.fixture(scope="module")
def verified():
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array([20.0, -15.0, 10.0]) * 1e-3, np.radians([0.3, -0.2, 0.25]))
    return plan_merge(model, MergeSpec(initial, Pose.identity(), standoff_distance=0.002, creep_speed=0.002))


def expected_rows(verified) -> np.ndarray:
    plan, report = verified.plan, verified.report
    times = np.unique(np.concatenate([plan.sample_times(report.sample_rate), report.points.time]))
    samples = plan.sample(times)
    columns = [samples.time]
    for k in range(12):
        columns += [samples.axis_position[:, k], samples.axis_velocity[:, k], samples.axis_acceleration[:, k]]
        columns += [samples.axis_force[:, k]]
    return np.column_stack(columns)


def test_the_csv_round_trips_every_sample_exactly_in_small_chunks(verified, monkeypatch):
    monkeypatch.setattr(plan_export, "EXPORT_CHUNK", 777)  # many chunks, one of them partial
    stream = io.StringIO()
    plan_export.write_csv(verified, stream)
    lines = stream.getvalue().splitlines()
    assert lines[0].split(",") == plan_export.sample_header(verified)
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    np.testing.assert_array_equal(rows, expected_rows(verified))


def test_the_json_holds_the_summary_and_every_row(verified, monkeypatch):
    monkeypatch.setattr(plan_export, "EXPORT_CHUNK", 1000)
    stream = io.StringIO()
    plan_export.write_json(verified, stream)
    document = json.loads(stream.getvalue())
    assert document["verification"]["passed"] is True and document["docking_duration"] > 0.0
    assert document["samples"]["columns"] == plan_export.sample_header(verified)
    np.testing.assert_array_equal(np.array(document["samples"]["rows"]), expected_rows(verified))
