"""analysis/run_summary: the run summary as a typed record whose keys are declared once."""

import json
import math
import pickle

import pytest

from heavylift.analysis.run_summary import ABSENT, SUMMARY_KEYS, RunSummary
from heavylift.studies.runs import json_safe


def test_the_keys_come_out_in_the_declared_order_whatever_order_they_went_in():
    given = {"reason": None, "scenario": "pickup", "object_lift_m": 0.41, "success": True}
    record = RunSummary.from_dict(given)
    assert list(record) == ["scenario", "success", "object_lift_m", "reason"]
    assert list(record.to_dict()) == list(record)
    assert [k for k in SUMMARY_KEYS if k in given] == list(record)


def test_a_key_the_run_lacks_is_not_in_the_record_nor_in_its_json():
    record = RunSummary.from_dict({"scenario": "circle", "reason": None, "zmp_margin_min_m": math.nan})
    assert "object_lift_m" not in record and record.object_lift_m is ABSENT
    assert record.get("object_lift_m", "none") == "none"
    with pytest.raises(KeyError):
        record["object_lift_m"]
    assert record["reason"] is None  # a key that is there with the value None is not absent
    assert json.loads(json.dumps(json_safe(record))) == {"scenario": "circle", "reason": None,
                                                         "zmp_margin_min_m": None}


def test_a_key_not_declared_is_refused():
    with pytest.raises(KeyError, match="not_a_key"):
        RunSummary.from_dict({"scenario": "pickup", "not_a_key": 1.0})


def test_the_record_survives_a_trip_to_a_worker_process():
    record = RunSummary.from_dict({"scenario": "pickup", "success": False, "faults": [{"kind": "ft"}]})
    back = pickle.loads(pickle.dumps(record))
    assert back == record and back.object_lift_m is ABSENT and dict(back) == dict(record)


def test_its_json_is_the_json_of_the_mapping_it_was_built_from():
    built = {"scenario": "pickup_quick", "planner": "bpb", "seed": 0, "success": True, "max_plate_tilt_deg": 0.1,
             "object_target_m": [0.2, 0.0, 0.6], "faults": [], "reason": None,
             "controller_tick_us": {"median": 30.0, "p99": math.inf}}
    assert json.dumps(json_safe(RunSummary.from_dict(built)), indent=2) == json.dumps(json_safe(built), indent=2)


def test_a_controller_declares_its_own_keys_and_they_sit_after_controller(monkeypatch: pytest.MonkeyPatch) -> None:
    """A registered controller's ``summary_keys`` are summary keys (its file is the one place), written
    right after ``controller``; the same key without a controller declaring it is refused."""
    from heavylift.core.control import registry

    class Toy:
        summary_keys = ("toy_ticks",)

    data = {"controller_tick_us": {"median": 1.0}, "toy_ticks": 7, "controller": "toy", "scenario": "s"}
    with pytest.raises(KeyError, match="toy_ticks"):
        RunSummary.from_dict(data)
    monkeypatch.setitem(registry.CONTROLLERS, "toy", Toy)  # type: ignore[arg-type]
    record = RunSummary.from_dict(data)
    keys = list(record)
    assert keys.index("toy_ticks") == keys.index("controller") + 1 < keys.index("controller_tick_us")
    assert record["toy_ticks"] == 7 and record.replace(toy_ticks=8)["toy_ticks"] == 8
