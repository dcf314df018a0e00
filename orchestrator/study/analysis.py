"""The analyses of `quadload study`: numbers from a sweep's case results, by signal name only.

Each sweep file's [study] table names one kind:
- deviation:   each case against a reference case (max and RMS over time of |signal - reference|),
               against one axis, with the log-log slope;
- threshold:   a tracking error against one axis and the largest axis value that still tracks
               (run completed and max |error| after `after` seconds <= tolerance, as for every
               smaller value);
- heatmap:     a tracking MSE over two axes, cells that do not track marked;
- convergence: error against a fine reference case as one axis (a step) grows, one series per value
               of a second axis (`series`), with the observed order (log-log slope);
- trend:       the ultimate bound (max |error| after `after`) against one axis, with the slope;
- scaling:     per value of one axis, the tracking MSE, the ultimate bound and the peak (largest value
               over the run and over its columns) of each signal of `peaks`, each with its slope.
Signals are patterns over recorded columns ('plant.load.x[*]'); a group's value at a sample is the
Euclidean norm over its columns. See docs/study.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import patterns
from ..errors import ScenarioError
from ..results import read_results
from .sweep import Sweep
from .sweep_run import CaseResult

KINDS = ("deviation", "threshold", "heatmap", "convergence", "trend", "scaling")


@dataclass
class Section:
    """What the report shows of one sweep: a table, findings in words, and what to plot."""
    sweep: Sweep
    kind: str
    title: str
    text: str
    columns: list[str]
    rows: list[list]
    findings: list[str]
    plot: dict = field(default_factory=dict)


class _Spec:
    """The [study] table, each read naming file and key."""

    def __init__(self, sweep: Sweep):
        self.sweep, self.data, self.file = sweep, sweep.study, str(sweep.path)

    def error(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(self.file, f"study.{key}", message)

    def get(self, key, types, default=None, what=""):
        value = self.data.get(key, default)
        if value is None or not isinstance(value, types) or isinstance(value, bool) and bool not in types:
            raise self.error(key, f"is required: {what}" if value is None else f"must be {what}, got {value!r}")
        return value

    def number(self, key, default=None, what="a positive number"):
        value = self.get(key, (int, float), default, what)
        if not (math.isfinite(value) and value > 0):
            raise self.error(key, f"must be {what}, got {value!r}")
        return float(value)

    def axis(self, key="axis", name=None) -> str:
        """The [grid] axis named by `key` (or `name`, an entry of `key`'s list)."""
        if name is None:
            name = self.get(key, (str,), what="a [grid] axis of this sweep")
        elif not isinstance(name, str):
            raise self.error(key, f"must name [grid] axes, got {name!r}")
        if not any(name == a for c in self.sweep.cases for a, _ in c.labels):
            axes = sorted({a for c in self.sweep.cases for a, _ in c.labels})
            raise self.error(key, f"'{name}' is not a [grid] axis; axes: {', '.join(axes) or 'none'}")
        return name

    def signals(self, key="signals") -> dict[str, str]:
        value = self.get(key, (dict, str), what="a pattern or a table name -> pattern ('plant.load.x[*]')")
        value = {"error": value} if isinstance(value, str) else value
        if not value or not all(isinstance(v, str) for v in value.values()):
            raise self.error(key, "must be a pattern or a table name -> pattern")
        return value


KEYS = {"deviation": ("axis", "signals", "reference"), "threshold": ("axis", "error", "after", "tolerance"),
        "heatmap": ("axes", "error", "after", "tolerance"), "convergence": ("axis", "series", "signals", "reference"),
        "trend": ("axis", "error", "after"), "scaling": ("axis", "error", "after", "peaks")}


def _options(spec: _Spec, kind: str) -> dict:
    """The [study] keys an analysis of `kind` reads, checked (the one place they are read)."""
    need, o = KEYS[kind], {}
    for key in ("axis", "series"):
        if key in need:
            o[key] = spec.axis(key)
    if "axes" in need:
        axes = spec.get("axes", (list,), what="two [grid] axes, [rows, columns]")
        if len(axes) != 2:
            raise spec.error("axes", f"must name two [grid] axes, got {axes!r}")
        o["axes"] = [spec.axis("axes", a) for a in axes]
    for key in ("signals", "peaks"):
        if key in need:
            o[key] = spec.signals(key)
    if kind == "convergence" and len(o["signals"]) != 1:
        raise spec.error("signals", "must name one signal group (the error whose order is fitted)")
    if "reference" in need:
        o["reference"] = spec.sweep.case(spec.get("reference", (str,), what="the name of the reference case")).name
    if "error" in need:
        o["error"] = spec.get("error", (str,), what="a pattern of error signals ('ctrl.ctrl.e_x[*]')")
    if "after" in need:
        o["after"] = spec.number("after", what="seconds after which the error is judged")
    if "tolerance" in need:
        o["tolerance"] = spec.number("tolerance", what="the largest max |error| after `after` that counts as tracking")
    elif kind == "convergence":  # optional: errors above it count as unstable
        o["tolerance"] = spec.number("tolerance", what="the largest error of a converging case") \
            if "tolerance" in spec.data else math.inf
    if kind == "deviation":
        o["expected"] = spec.data.get("expected_slope")
    return o


def _reference(spec: _Spec, results: list[CaseResult], name: str) -> "_Data":
    ref = next(r for r in results if r.case.name == name)
    if not _completed(ref):
        raise spec.error("reference", f"the reference case '{name}' did not complete: {ref.error}")
    return _Data(ref, spec.file)


# -- reading results ---------------------------------------------------------------------------
class _Data:
    def __init__(self, result: CaseResult, where: str):
        self.result, self.where = result, where
        self.columns, self.data = read_results(result.folder)
        self.t = self.data[:, 0]

    def group(self, pattern: str) -> np.ndarray:
        idx = [k for k, c in enumerate(self.columns) if k and patterns.match(pattern, c) is not None]
        if not idx:
            raise ScenarioError(self.where, pattern, f"matches no recorded column of case '{self.result.case.name}'")
        return self.data[:, idx]


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(x * x, axis=1))


def _on_common_times(a: _Data, b: _Data) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the samples both runs recorded (same times to 1 ns)."""
    ta, tb = np.round(a.t * 1e9).astype(np.int64), np.round(b.t * 1e9).astype(np.int64)
    common, ia, ib = np.intersect1d(ta, tb, return_indices=True)
    if len(common) < 2:
        raise ScenarioError(a.where, "record.interval", f"cases '{a.result.case.name}' and '{b.result.case.name}' "
                            "share fewer than 2 sample times: record both at a common interval")
    return ia, ib


def slope(x, y) -> float:
    """Least-squares slope of log y against log x (NaN with fewer than two usable points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def fmt(x) -> str:
    if isinstance(x, str):
        return x
    if x is None or isinstance(x, float) and math.isnan(x):
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _tracking(d: _Data, error: str, after: float) -> tuple[float, float, float]:
    """(MSE over the run, max and RMS after `after`) of |error|."""
    e = _norm(d.group(error))
    late = e[d.t >= after - 1e-12]
    mse = float(np.mean(e * e))
    if len(late) == 0:
        return mse, math.nan, math.nan
    return mse, float(np.max(late)), float(np.sqrt(np.mean(late * late)))


def _completed(r: CaseResult) -> bool:
    return r.status == "ok"


def _why(r: CaseResult) -> str:
    return "ok" if _completed(r) else "failed: " + (r.error or "unknown")


# -- the analyses ------------------------------------------------------------------------------
def deviation(spec: _Spec, o: dict, results: list[CaseResult]) -> Section:
    axis, signals, expected = o["axis"], o["signals"], o["expected"]
    rd = _reference(spec, results, o["reference"])
    rows, series = [], {g: ([], [], []) for g in signals}
    for r in sorted((r for r in results if r.case.label(axis) is not None), key=lambda r: r.case.label(axis)):
        row = [r.case.label(axis), _why(r)]
        for g, pattern in signals.items():
            if _completed(r):
                d = _Data(r, spec.file)
                ia, ib = _on_common_times(d, rd)
                dev = _norm(d.group(pattern)[ia] - rd.group(pattern)[ib])
                mx, rms = float(np.max(dev)), float(np.sqrt(np.mean(dev * dev)))
                series[g][0].append(r.case.label(axis)), series[g][1].append(mx), series[g][2].append(rms)
            else:
                mx = rms = math.nan
            row += [mx, rms]
        rows.append(row)
    findings = []
    for g, (x, mx, rms) in series.items():
        s_max, s_rms = slope(x, mx), slope(x, rms)
        theory = f" (theory: about {fmt(float(expected))})" if expected is not None else ""
        span = (f"; max deviation {fmt(mx[0])} at {axis} = {fmt(x[0])} to {fmt(mx[-1])} at {fmt(x[-1])}"
                if mx else "")
        findings.append(f"{g}: max deviation slope {s_max:.2f}, RMS deviation slope {s_rms:.2f}{theory}{span}.")
        series[g] = {"x": x, "max": mx, "rms": rms, "slope_max": s_max, "slope_rms": s_rms}
    columns = [axis, "run"] + [f"{g} {m}" for g in signals for m in ("max", "RMS")]
    return Section(spec.sweep, "deviation", "", "", columns, rows, findings,
                   {"axis": axis, "series": series, "reference": o["reference"]})


def threshold(spec: _Spec, o: dict, results: list[CaseResult]) -> Section:
    axis, error, after, tol = o["axis"], o["error"], o["after"], o["tolerance"]
    rows, points = [], []
    for r in sorted((r for r in results if r.case.label(axis) is not None), key=lambda r: r.case.label(axis)):
        mse, mx, rms = _tracking(_Data(r, spec.file), error, after) if _completed(r) else (math.nan,) * 3
        tracks = _completed(r) and mx <= tol
        rows.append([r.case.label(axis), _why(r), mse, mx, rms, "yes" if tracks else "no"])
        points.append((r.case.label(axis), mx, tracks))
    good = None
    for x, _, tracks in points:  # the largest value with every smaller one tracking
        if not tracks:
            break
        good = x
    bad = next((x for x, _, tracks in points if not tracks), None)
    if good is None:
        finding = f"no value of {axis} tracks (tolerance {fmt(tol)} after {fmt(after)} s)."
    elif bad is None:
        finding = (f"every value of {axis} tracks up to {fmt(good)}, the largest tried (tolerance {fmt(tol)} after "
                   f"{fmt(after)} s): the boundary lies beyond the grid.")
    else:
        finding = (f"boundary: the largest {axis} that still tracks is {fmt(good)}; {fmt(bad)} does not "
                   f"(tolerance {fmt(tol)} m after {fmt(after)} s), so delta lies in ({fmt(good)}, {fmt(bad)}].")
    return Section(spec.sweep, "threshold", "", "", [axis, "run", "MSE", f"max after {fmt(after)} s",
                   f"RMS after {fmt(after)} s", "tracks"], rows, [finding],
                   {"axis": axis, "points": points, "tolerance": tol, "boundary": (good, bad)})


def heatmap(spec: _Spec, o: dict, results: list[CaseResult]) -> Section:
    (ya, xa), error, after, tol = o["axes"], o["error"], o["after"], o["tolerance"]
    results = [r for r in results if r.case.label(xa) is not None and r.case.label(ya) is not None]
    xs = sorted({r.case.label(xa) for r in results})
    ys = sorted({r.case.label(ya) for r in results})
    mse = np.full((len(ys), len(xs)), np.nan)
    stable = np.zeros((len(ys), len(xs)), bool)
    rows = []
    for r in sorted(results, key=lambda r: (r.case.label(ya), r.case.label(xa))):
        i, k = ys.index(r.case.label(ya)), xs.index(r.case.label(xa))
        m, mx, _ = _tracking(_Data(r, spec.file), error, after) if _completed(r) else (math.nan,) * 3
        mse[i, k], stable[i, k] = m, _completed(r) and mx <= tol
        rows.append([r.case.label(ya), r.case.label(xa), _why(r), m, mx, "yes" if stable[i, k] else "no"])
    unstable = [f"({fmt(ys[i])}, {fmt(xs[k])})" for i in range(len(ys)) for k in range(len(xs)) if not stable[i, k]]
    best = np.nanargmin(np.where(stable, mse, np.nan)) if stable.any() else None
    findings = [f"{int(stable.sum())} of {stable.size} rate pairs track (max |error| <= {fmt(tol)} m after "
                f"{fmt(after)} s)" + (f"; not tracking ({ya}, {xa}): " + ", ".join(unstable) if unstable else "") + "."]
    if best is not None:
        i, k = divmod(int(best), len(xs))
        findings.append(f"lowest MSE {fmt(float(mse[i, k]))} m^2 at {ya} = {fmt(ys[i])}, {xa} = {fmt(xs[k])}.")
    return Section(spec.sweep, "heatmap", "", "", [ya, xa, "run", "MSE", f"max after {fmt(after)} s", "tracks"],
                   rows, findings, {"x": xs, "y": ys, "xaxis": xa, "yaxis": ya, "mse": mse, "stable": stable})


def convergence(spec: _Spec, o: dict, results: list[CaseResult]) -> Section:
    axis, series_axis, tol = o["axis"], o["series"], o["tolerance"]
    rd = _reference(spec, results, o["reference"])
    (g, pattern), = o["signals"].items()
    groups: dict = {}
    rows = []
    for r in sorted((r for r in results if r.case.label(axis) is not None),
                    key=lambda r: (str(r.case.label(series_axis)), r.case.label(axis))):
        err = math.nan
        if _completed(r):
            d = _Data(r, spec.file)
            ia, ib = _on_common_times(d, rd)
            err = float(np.max(_norm(d.group(pattern)[ia] - rd.group(pattern)[ib])))
        groups.setdefault(r.case.label(series_axis), ([], []))
        groups[r.case.label(series_axis)][0].append(r.case.label(axis))
        groups[r.case.label(series_axis)][1].append(err)
        rows.append([r.case.label(series_axis), r.case.label(axis), _why(r), err])
    findings = []
    for name, (x, y) in groups.items():
        ok = [(a, b) for a, b in zip(x, y) if b <= tol]  # NaN (did not complete) is never <= tol
        lost = [a for a, b in zip(x, y) if not b <= tol]
        order = slope([a for a, _ in ok], [b for _, b in ok])
        limit = f" or its error exceeded {fmt(tol)}" if math.isfinite(tol) else ""
        findings.append(f"{name}: observed order {order:.2f} (max {g} error {fmt(ok[0][1]) if ok else '-'} at "
                        f"{axis} = {fmt(ok[0][0]) if ok else '-'} to {fmt(ok[-1][1]) if ok else '-'} at "
                        f"{fmt(ok[-1][0]) if ok else '-'})" + (f"; the run stopped{limit} at {axis} = "
                        + ", ".join(fmt(a) for a in lost) if lost else "") + ".")
        groups[name] = {"x": x, "y": y, "order": order}
    return Section(spec.sweep, "convergence", "", "", [series_axis, axis, "run", f"max {g} error"], rows, findings,
                   {"axis": axis, "series": groups, "signal": g, "reference": o["reference"], "tolerance": tol})


def direction(y: list[float]) -> str:
    """How a series goes along the axis: "grows" or "shrinks" (at every step), else in words."""
    steps = [b - a for a, b in zip(y, y[1:])]
    if not steps:
        return "one point: no direction"
    if all(d > 0 for d in steps):
        return "grows"
    if all(d < 0 for d in steps):
        return "shrinks"
    overall = "grows" if y[-1] > y[0] else "shrinks" if y[-1] < y[0] else "ends where it began"
    return f"neither grows nor shrinks at every step; overall it {overall}"


def trend(spec: _Spec, o: dict, results: list[CaseResult]) -> Section:
    axis, error, after = o["axis"], o["error"], o["after"]
    rows, x, y = [], [], []
    for r in sorted((r for r in results if r.case.label(axis) is not None), key=lambda r: r.case.label(axis)):
        mse, mx, rms = _tracking(_Data(r, spec.file), error, after) if _completed(r) else (math.nan,) * 3
        rows.append([r.case.label(axis), _why(r), mse, mx, rms])
        if math.isfinite(mx):
            x.append(r.case.label(axis)), y.append(mx)
    s = slope(x, y)
    lost = [row[0] for row in rows if not math.isfinite(row[3])]
    way = direction(y)
    findings = [f"ultimate bound (max |error| after {fmt(after)} s): {fmt(y[0]) if y else '-'} m at {axis} = "
                f"{fmt(x[0]) if x else '-'} to {fmt(y[-1]) if y else '-'} m at {axis} = {fmt(x[-1]) if x else '-'}"
                f" ({way}); log-log slope {s:.2f}"
                + (f"; did not complete at {axis} = " + ", ".join(fmt(a) for a in lost) if lost else "") + "."]
    findings.append({"grows": "the bound grows at every step of the axis.",
                     "shrinks": "the bound shrinks at every step of the axis."}.get(way, f"the bound {way}."))
    return Section(spec.sweep, "trend", "", "", [axis, "run", "MSE", f"max after {fmt(after)} s",
                   f"RMS after {fmt(after)} s"], rows, findings, {"axis": axis, "x": x, "y": y, "slope": s})


def scaling(spec: _Spec, o: dict, results: list[CaseResult]) -> Section:
    axis, error, after, peaks = o["axis"], o["error"], o["after"], o["peaks"]
    measures = ["MSE", f"max after {fmt(after)} s", *(f"peak {name}" for name in peaks)]
    rows, x, y = [], [], {m: [] for m in measures}
    for r in sorted((r for r in results if r.case.label(axis) is not None), key=lambda r: r.case.label(axis)):
        values = [math.nan] * len(measures)
        if _completed(r):
            d = _Data(r, spec.file)
            values = [*_tracking(d, error, after)[:2], *(float(np.max(d.group(p))) for p in peaks.values())]
            x.append(r.case.label(axis))
            for m, v in zip(measures, values):
                y[m].append(v)
        rows.append([r.case.label(axis), _why(r), *values])
    findings = [f"{m}: {fmt(v[0])} at {axis} = {fmt(x[0])} to {fmt(v[-1])} at {fmt(x[-1])}; log-log slope "
                f"{slope(x, v):.2f}." for m, v in y.items() if v]
    lost = [row[0] for row in rows if row[1] != "ok"]
    if lost or not x:
        findings.append(f"did not complete at {axis} = " + (", ".join(fmt(a) for a in lost) or "any value") + ".")
    return Section(spec.sweep, "scaling", "", "", [axis, "run", *measures], rows, findings,
                   {"axis": axis, "x": x, "mse": y["MSE"], "peaks": {name: y[f"peak {name}"] for name in peaks}})


ANALYSES = {"deviation": deviation, "threshold": threshold, "heatmap": heatmap, "convergence": convergence,
            "trend": trend, "scaling": scaling}


def _kind(spec: _Spec) -> str:
    kind = spec.get("kind", (str,), what=f"one of {KINDS}")
    if kind not in ANALYSES:
        raise spec.error("kind", f"must be one of {KINDS}, got {kind!r}")
    return kind


def analyse(sweep: Sweep, results: list[CaseResult]) -> Section:
    spec = _Spec(sweep)
    kind = _kind(spec)
    section = ANALYSES[kind](spec, _options(spec, kind), results)
    section.title = str(sweep.study.get("title", sweep.description or sweep.name))
    section.text = str(sweep.study.get("text", ""))
    return section


def check_study(sweep: Sweep) -> None:
    """The [study] table's form, before any case runs (names of signals are checked on the results)."""
    spec = _Spec(sweep)
    _options(spec, _kind(spec))
