"""The Ray study example on a local Ray instance equals the study run locally."""

import importlib.util

import pytest

import imp_robot as imp
from conftest import ROOT

ray = pytest.importorskip("ray")


def test_a_study_on_ray_equals_the_local_study():
    path = ROOT / "examples" / "studies" / "ray_study.py"
    spec = importlib.util.spec_from_file_location("ray_study", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    vary = {"model error mass": "-30%..30%"}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        report = example.ray_study(
            "examples/tolerance_gains.imp", vary, runs=6, seed=5, duration=0.3, shards=3
        )
    finally:
        ray.shutdown()
    local = imp.study("examples/tolerance_gains.imp", vary=vary, runs=6, seed=5, duration=0.3)
    assert report == local.report
