"""bench.run's bookkeeping: each section saved when done, a failed one reported and not papered over."""
import json

import bench.run as br


def test_a_failed_section_is_reported_and_the_others_are_kept(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(br, "RESULTS", tmp_path)
    (tmp_path / "stiffness.json").write_text(json.dumps({"machine": "old", "ratio": 1.0}))  # an earlier run's

    def boom(args, tmp):
        raise RuntimeError("boom")
    monkeypatch.setattr(br, "size", lambda args, tmp: {"exponent": 0.5})
    monkeypatch.setattr(br, "stiffness", boom)
    seen = {}
    monkeypatch.setattr(br, "markdown", lambda args, res: seen.update(res) or ["table"])

    code = br.main(["--only", "size", "stiffness", "--no-doc"])

    assert code == 1
    assert json.loads((tmp_path / "size.json").read_text())["exponent"] == 0.5
    assert seen["failed"] == {"stiffness": "RuntimeError: boom"}
    assert "stiffness" not in seen                    # not filled in from the earlier file
    assert "bench: stiffness FAILED: boom" in capsys.readouterr().out


def test_runtime_gives_each_backend_its_factor_and_the_share_of_the_floor(monkeypatch):
    walls = {"direct": 1.0, "fmu": 1.1, "libcosim": 4.0}

    def process(scenario, sets, backend):   # 40 s simulated; the models' steps take 0.25 s
        short = "stop_time=0.1" in sets
        return {"wall": 0.0 if short else walls[backend], "final_time": 0.1 if short else 40.0,
                "floor": None if backend == "libcosim" else 0.25}
    monkeypatch.setattr(br, "whole_process", process)
    out = br.runtime(type("Args", (), {"repeats": 3})(), None)
    rows = {(r["scenario"], tuple(r["set"]), r["backend"]): r for r in out["rows"]}
    jacobi = rows[("multirate_default", ("coupling=jacobi",), "libcosim")]
    assert (jacobi["rtf"], jacobi["of_floor"], jacobi["target_rtf"]) == (10.0, 0.0625, 25.0)
    assert rows[("paper_nominal", (), "fmu")]["rtf"] == 40.0 / 1.1
    assert [f["ratio"] for f in out["fmi"]] == [1.1, 1.1, 1.1]   # fmu over direct, per case
    assert len(br.runtime_markdown(out)) > 5


def test_a_clean_run_exits_0(tmp_path, monkeypatch):
    monkeypatch.setattr(br, "RESULTS", tmp_path)
    monkeypatch.setattr(br, "size", lambda args, tmp: {"exponent": 0.5})
    monkeypatch.setattr(br, "markdown", lambda args, res: [])
    assert br.main(["--only", "size", "--no-doc"]) == 0
