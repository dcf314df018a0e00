"""`quadload study --quick` over the shipped sweep files: the report and what it must state."""
from __future__ import annotations

import re

import pytest

from orchestrator.errors import ScenarioError
from orchestrator.study.analysis import fmt, slope
from orchestrator.study.report import study

from support.scenarios import SCENARIOS

# one worker runs all its tests, so its module fixtures are made once
pytestmark = pytest.mark.xdist_group("test_study_report")

SWEEPS = ["sweep_cable_eps", "sweep_attitude_eps", "sweep_rates", "sweep_coupling", "sweep_disturbance",
          "sweep_quadrotors"]


@pytest.fixture(scope="module")
def quick_study(registered_fmus, tmp_path_factory):  # noqa: F811
    out = tmp_path_factory.mktemp("study")
    report = study([SCENARIOS / f"{s}.toml" for s in SWEEPS], out, quick=True, workers=2, fmu_dir=registered_fmus)
    return out, report.read_text(encoding="utf-8")


def number(pattern: str, text: str) -> float:
    m = re.search(pattern, text)
    assert m, f"not in the report: {pattern}"
    return float(m[1])


def test_the_report_states_the_cable_slope_at_least_linear_as_proposition_3_bounds(quick_study):
    _, text = quick_study
    for group in ("position", "attitude"):
        s = number(group + r": max deviation slope ([-\d.]+),", text)
        assert s >= 0.9, f"{group}: slope {s}: the elastic loop does not approach the inelastic one as O(eps)"


def test_the_report_states_the_attitude_boundary(quick_study):
    _, text = quick_study
    m = re.search(r"boundary: the largest att\*\.eps that still tracks is ([\d.e-]+); ([\d.e-]+) does not", text)
    assert m, "no boundary (delta of Corollary 1) in the report"
    assert float(m[1]) < float(m[2])


def test_the_report_states_each_cables_peak_tension_falling_as_1_over_n_and_tracking_independent_of_n(quick_study):
    """The allocation spreads the load's force evenly over the n cables (n points on one ellipse), so
    the peak tension goes as 1/N (the load's weight and the disturbance it rejects do not depend on N);
    the load loop, which sets the tracking, is the same for every N."""
    out, text = quick_study
    rows = [line.split(",") for line in (out / "sweep_quadrotors.csv").read_text().splitlines()[1:]]
    assert [(r[0], r[1]) for r in rows] == [("3", "ok"), ("8", "ok")]
    s = number(r"peak cable tension: [\d.]+ at quadrotors = 3 to [\d.]+ at 8; log-log slope ([-\d.]+)\.", text)
    assert abs(s + 1.0) < 0.1, s
    assert abs(number(r"- MSE: [\d.e-]+ at quadrotors = 3 to [\d.e-]+ at 8; log-log slope ([-\d.]+)\.", text)) < 0.1


def test_every_section_has_its_figure_table_and_measured_lines(quick_study):
    out, text = quick_study
    for s in SWEEPS:
        assert (out / f"{s}.png").stat().st_size > 1000 and (out / f"{s}.csv").is_file()
        assert f"Sweep `{s}.toml`" in text
    for kind in ("observed order", "rate pairs track", "ultimate bound"):
        assert kind in text
    assert "nan" not in text.lower()


def test_the_coupling_orders_are_fitted_from_the_errors_in_the_table(quick_study):
    out, text = quick_study
    rows = [line.split(",") for line in (out / "sweep_coupling.csv").read_text().splitlines()[1:]]
    for scheme in ("gauss-seidel", "jacobi", "jacobi+linear"):
        pts = [(float(r[1]), float(r[3])) for r in rows if r[0] == scheme and r[2] == "ok"]
        if len(pts) < 2:
            continue
        fitted = slope(*zip(*pts))
        assert f"{scheme}: observed order {fitted:.2f}" in text


def test_a_second_run_reuses_every_case_and_writes_the_same_bytes(quick_study, registered_fmus):  # noqa: F811
    out, text = quick_study
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    seen = []
    study([SCENARIOS / f"{s}.toml" for s in SWEEPS], out, quick=True, workers=2, fmu_dir=registered_fmus,
          on_progress=lambda name, done, total, failed, wall: seen.append((done, total)))
    assert all(done == total for done, total in seen), "a finished case was run again"
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_study_table_errors_name_the_file_and_key_before_anything_runs(tmp_path, quadload):  # noqa: F811
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{SCENARIOS / "toy_loop.toml"}"\nbackend = "direct"\n[grid]\n"gain.k" = [1.0]\n'
                     '[study]\nkind = "threshold"\naxis = "gain.kk"\nerror = "gain.y"\nafter = 0.5\ntolerance = 1.0\n')
    rc, _, err = quadload("study", sweep, "--out", tmp_path / "out")
    assert rc == 1 and f"{sweep}: study.axis: 'gain.kk' is not a [grid] axis; axes: gain.k" in err
    assert not (tmp_path / "out").exists()
    sweep.write_text(sweep.read_text().replace('kind = "threshold"', 'kind = "histogram"'))
    with pytest.raises(ScenarioError, match=r"study\.kind: must be one of"):
        study([sweep], tmp_path / "out")


def test_convergence_of_the_toy_loop_is_first_order_without_a_tolerance(tmp_path):
    """x' = -x coupled at step h (Gauss-Seidel, held input) is explicit Euler: x_n = (1 - h)^n, whose
    error at fixed t is first order in h; the fitted order must say 1 (no `tolerance`: every case counts)."""
    sweep = tmp_path / "conv.toml"
    sweep.write_text(f'base = "{SCENARIOS / "toy_loop.toml"}"\nbackend = "direct"\n'
                     '[set]\n"record.interval" = 0.04\n[grid]\nscheme = [{ value = "gs", coupling = "gauss-seidel" }]\n'
                     'step = [0.04, 0.02, 0.01, 0.005]\n[[cases]]\nname = "fine"\nset = { step = 0.0003125 }\n'
                     '[study]\nkind = "convergence"\naxis = "step"\nseries = "scheme"\nreference = "fine"\n'
                     'signals = { x = "integrator.x" }\n')
    text = study([sweep], tmp_path / "out", workers=1).read_text()
    order = number(r"gs: observed order ([\d.]+)", text)
    assert abs(order - 1.0) < 0.05, order
    sweep.write_text(sweep.read_text().replace('signals = { x = "integrator.x" }',
                                               'signals = { x = "integrator.x", y = "gain.y" }'))
    with pytest.raises(ScenarioError, match=r"study\.signals: must name one signal group"):
        study([sweep], tmp_path / "out2", workers=1)


def test_trend_states_a_growing_bound_as_growing_and_the_title_key_names_the_report(tmp_path):
    """toy_loop is linear: x(t) = x0 (1 - h)^(t/h), so the bound after 0.5 s is proportional to x0, grows at
    every step of the x0 axis with log-log slope 1 (to rounding), and the report says it grows."""
    sweep = tmp_path / "growing.toml"
    sweep.write_text(f'title = "Toy loop: the bound against the start value"\nbase = "{SCENARIOS / "toy_loop.toml"}"\n'
                     'backend = "direct"\n[grid]\n"integrator.x0" = [0.5, 1.0, 2.0, 4.0]\n'
                     '[study]\nkind = "trend"\naxis = "integrator.x0"\nerror = "integrator.x"\nafter = 0.5\n')
    text = study([sweep], tmp_path / "out", workers=1).read_text()
    assert text.startswith("# Toy loop: the bound against the start value\n")
    bound = 0.99 ** 50          # explicit Euler, h = 0.01, x' = -x: the bound after 0.5 s for x0 = 1
    assert (f"ultimate bound (max |error| after 0.5 s): {fmt(0.5 * bound)} m at integrator.x0 = 0.5 to "
            f"{fmt(4.0 * bound)} m at integrator.x0 = 4 (grows); log-log slope 1.00.") in text
    assert "the bound grows at every step of the axis." in text and "shrink" not in text


def test_a_study_runs_all_its_sweeps_in_one_pool_of_workers(tmp_path, monkeypatch):
    """Two sweeps, two spawned workers: one executor for the study, whose workers start once (each spawn
    imports the project again), not once per sweep; run again with every case reused, no executor."""
    import multiprocessing
    import orchestrator.study.sweep_run as sweep_run
    started, made = [], []
    spawn = multiprocessing.get_context("spawn").Process
    real_start, real_executor = spawn.start, sweep_run.executor

    def start(process):
        started.append(process.name)
        return real_start(process)

    def executor(*a, **k):
        made.append(a)
        return real_executor(*a, **k)
    monkeypatch.setattr(spawn, "start", start)
    monkeypatch.setattr(sweep_run, "executor", executor)
    sweeps = []
    for name, axis in (("a", "integrator.x0"), ("b", "gain.k")):
        sweeps.append(tmp_path / f"{name}.toml")
        sweeps[-1].write_text(f'base = "{SCENARIOS / "toy_loop.toml"}"\nbackend = "direct"\n[grid]\n"{axis}" = [1.0, 2.0]\n'
                              f'[study]\nkind = "trend"\naxis = "{axis}"\nerror = "integrator.x"\nafter = 0.5\n')
    text = study(sweeps, tmp_path / "out", workers=2).read_text()
    assert "Sweep `a.toml`" in text and "Sweep `b.toml`" in text
    assert len(made) == 1 and 1 <= len(started) <= 2, (made, started)   # workers start on demand, at most 2
    made.clear(), started.clear()
    assert study(sweeps, tmp_path / "out", workers=2).read_text() == text
    assert made == [] and started == []
