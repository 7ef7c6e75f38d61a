"""Tests of imp_robot.study and merge: the CLI's report, shards, the worst case, refusals."""

import json

import pytest

import imp_robot as imp
from conftest import run_imp

FILE = "examples/tolerance_gains.imp"
VARY = {"model error mass": "-30%..30%"}


def small(**kwargs):
    args = dict(vary=VARY, runs=4, seed=3, duration=0.3)
    args.update(kwargs)
    return imp.study(FILE, **args)


def test_the_report_is_imp_studys(imp_bin):
    cli = run_imp(
        imp_bin, "study", FILE, "--vary", "model error mass", "-30%..30%",
        "--runs", "4", "--seed", "3", "--duration", "0.3", "--json",
    )
    report = small().report
    assert report == json.loads(cli.stdout)
    phase = report["phases"][0]
    assert phase["name"] == "regulate"
    assert 0.0 <= phase["success_rate"] <= 1.0
    assert phase["final_error"]["min"] <= phase["final_error"]["p50"] <= phase["final_error"]["max"]
    assert report["worst"]["parameters"][0][0] == "model error mass"
    assert -0.3 <= report["worst"]["parameters"][0][1][0] <= 0.3


def test_threads_and_the_range_form_do_not_change_the_result():
    one = small(threads=1).report
    assert small(threads=2).report == one
    assert small(vary={"model error mass": (-0.3, 0.3)}).report == one
    assert small(vary=[("model error mass", "-0.3..0.3")]).report == one


def test_shards_merge_into_the_whole_study():
    whole = small().report
    shards = [small(shard=(k, 3)) for k in (1, 2, 3)]
    assert [s.shard for s in shards] == [(1, 3), (2, 3), (3, 3)]
    assert imp.merge(shards) == whole
    assert imp.merge([s.to_json() for s in reversed(shards)]) == whole
    with pytest.raises(imp.StudyError) as caught:
        imp.merge(shards[:2])
    assert caught.value.code == "E1307"
    with pytest.raises(imp.StudyError) as caught:
        imp.merge(["{}"])
    assert caught.value.code == "E1308"


def test_the_worst_case_reruns_to_the_same_numbers():
    result = small()
    worst = result.report["worst"]
    rerun = imp.run(result.program(), trace=False).phases[0]
    assert rerun["valleys"][0]["final_error"] == worst["phases"][0]["final_error"]
    assert rerun["peak_speed"] == worst["phases"][0]["peak_speed"]
    runs = result.runs
    assert [r["run"] for r in runs] == [0, 1, 2, 3]
    assert worst["phases"][0]["final_error"] == max(r["phases"][0]["final_error"] for r in runs)


@pytest.mark.parametrize(
    "kwargs, code",
    [
        (dict(vary={"model eror mass": "0..1%"}), "E1301"),
        (dict(vary={"model error mass": "30%"}), "E1302"),
        (dict(vary={"model error mass": "30%..-30%"}), "E1303"),
        (dict(runs=0), "E1304"),
        (dict(shard=(3, 2)), "E1305"),
        (dict(vary={"noise seed": "0..10", "invader ghost time": "0..1%"}), "E1309"),
    ],
)
def test_refusals_raise_study_errors_with_codes(kwargs, code):
    with pytest.raises(imp.StudyError) as caught:
        small(**kwargs)
    assert caught.value.code == code
    assert caught.value.help
