"""/metrics in the Prometheus text format, after a real grading on both databases."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from server.metrics import Histogram

from .conftest import wait_graded
from .test_api import example_files


def samples(text: str) -> dict[str, float]:
    """``name{labels}`` -> value, for every sample line (comments checked for HELP and TYPE)."""
    out = {}
    for line in text.splitlines():
        if line.startswith("#"):
            assert line.split()[1] in ("HELP", "TYPE"), line
            continue
        name, value = line.rsplit(" ", 1)
        out[name] = float(value)
    return out


@pytest.mark.timeout(180)
def test_metrics_show_the_queue_the_grading_duration_and_results(service: TestClient, token: dict[str, str]) -> None:
    response = service.post("/api/v1/submissions", files=example_files(), data={"student": "m1"}, headers=token)
    assert response.status_code == 202, response.text
    wait_graded(service, token, response.json()["id"])
    answer = service.get("/metrics")
    assert answer.status_code == 200
    assert answer.headers["content-type"].startswith("text/plain; version=0.0.4")
    assert "# TYPE shadergrade_grading_duration_seconds histogram" in answer.text
    values = samples(answer.text)
    assert values["shadergrade_queue_depth"] >= 0
    count = values["shadergrade_grading_duration_seconds_count"]
    assert count >= 1 and values["shadergrade_grading_duration_seconds_sum"] > 0
    assert values['shadergrade_grading_duration_seconds_bucket{le="+Inf"}'] == count
    buckets = [v for k, v in values.items() if k.startswith("shadergrade_grading_duration_seconds_bucket")]
    assert buckets == sorted(buckets)  # cumulative
    assert values['shadergrade_results_total{status="graded"}'] >= 1
    assert {f'shadergrade_webhook_deliveries_total{{outcome="{o}"}}' for o in ("delivered", "failed", "refused")
            } <= values.keys()
    assert "shadergrade_webhook_deliveries_pending" in values


def test_histogram_buckets_are_cumulative_with_sum_and_count() -> None:
    histogram = Histogram([1.0, 0.5, 2.0])
    for value in (0.3, 0.5, 1.5, 400.0):
        histogram.observe(value)
    lines = histogram.lines("h", "help")
    assert lines[2:] == ['h_bucket{le="0.5"} 2', 'h_bucket{le="1"} 2', 'h_bucket{le="2"} 3',
                         'h_bucket{le="+Inf"} 4', "h_sum 402.3", "h_count 4"]
