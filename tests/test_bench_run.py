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


def test_realtime_failing_marks_fmi_failed_too(tmp_path, monkeypatch):
    monkeypatch.setattr(br, "RESULTS", tmp_path)
    (tmp_path / "fmi.json").write_text(json.dumps({"machine": "old", "rows": []}))

    def boom(args, tmp):
        raise RuntimeError("no FMUs")
    monkeypatch.setattr(br, "realtime_and_fmi", boom)
    seen = {}
    monkeypatch.setattr(br, "markdown", lambda args, res: seen.update(res) or [])
    assert br.main(["--only", "fmi", "--no-doc"]) == 1
    assert set(seen["failed"]) == {"realtime", "fmi"} and "fmi" not in seen


def test_a_clean_run_exits_0(tmp_path, monkeypatch):
    monkeypatch.setattr(br, "RESULTS", tmp_path)
    monkeypatch.setattr(br, "size", lambda args, tmp: {"exponent": 0.5})
    monkeypatch.setattr(br, "markdown", lambda args, res: [])
    assert br.main(["--only", "size", "--no-doc"]) == 0
