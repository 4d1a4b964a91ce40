"""The benchmark entry points run and report sane statistics (small sizes; no timing is asserted)."""

from __future__ import annotations

import re

from twin.cli.bench.run import bench_iteration, bench_run


def test_iteration_benchmark_counts_only_iterations_without_training() -> None:
    timing = bench_iteration(min_classes=12, timed_iterations=60, growth_iterations=300)
    assert 0 < timing.repeats <= 60
    assert timing.q1_ms <= timing.median_ms <= timing.q3_ms
    classes = int(re.search(r"\((\d+) classes", timing.name).group(1))  # type: ignore[union-attr]
    assert classes >= 12


def test_run_benchmark_reports_the_run() -> None:
    timing = bench_run("baseline", trials=3)
    assert timing.trials == 3 and timing.iterations == 60
    assert timing.wall_s > 0 and timing.budget_s is None


def test_bench_names_the_machine_its_engine_and_blas_kernel() -> None:
    from architecture.classifier import ENGINE
    from architecture.numeric_provenance import numpy_blas_core
    from twin.cli.bench import machine

    facts = machine()
    assert facts["cores"] >= 1 and facts["avx512f"] in ("yes", "no")
    assert facts["blas_core"] == numpy_blas_core()
    assert facts["engine"] == ENGINE
