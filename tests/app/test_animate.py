"""`quadload animate`: the frames it writes, where the bodies land in them, and its refusals."""
from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from matplotlib import colors
from PIL import Image

from components.plant.params import BOX_SIZE, PlantParams, box_inertia
from orchestrator.app import animate as anim
from orchestrator.app.scene import read_scene

from support.scenarios import SCENARIOS
from support.report import PAPER_SECONDS, cli

# the paper run, its animation and its report are made once per worker: these modules share a worker
pytestmark = pytest.mark.xdist_group("paper_run")

WHITE = np.array([255, 255, 255])
GIF_TOLERANCE = 12   # per channel: a frame's 256 colours are chosen per frame (Pillow's median cut)


def rgb(hex_colour: str) -> np.ndarray:
    return np.round(np.array(colors.to_rgb(hex_colour)) * 255).astype(int)


def gif_frame(path, k: int) -> np.ndarray:
    with Image.open(path) as im:
        im.seek(k)
        return np.asarray(im.convert("RGB")).astype(int)


def at(image: np.ndarray, where) -> np.ndarray:
    col, row = where
    return image[int(round(row)), int(round(col))]


def body_colour(body: str) -> np.ndarray:
    return rgb(anim.LOAD_COLOUR if body == "load" else anim.QUAD_COLOUR)


def closest(image: np.ndarray, where, colour, radius: int = 2) -> int:
    """How far the pixel nearest `colour` within `radius` of `where` is from it: a line 2 px wide is
    blended with the background at its edges, and a cable drawn over a body may cross the very point."""
    col, row = int(round(where[0])), int(round(where[1]))
    patch = image[row - radius:row + radius + 1, col - radius:col + radius + 1].reshape(-1, 3)
    return int(np.abs(patch - np.asarray(colour)).max(axis=1).min())


def test_animate_writes_a_gif_of_a_frame_every_twentieth_of_a_second(paper_animation):
    gif, printed = paper_animation
    assert printed.strip() == str(gif)
    with Image.open(gif) as im:
        frames, size, duration = im.n_frames, im.size, im.info["duration"]
    # 5 s at the default 20 frames per second, the first frame at t = 0 and the last at t = 5 s
    assert frames == int(PAPER_SECONDS * 20) + 1 >= 50
    assert size == (round(7.0 * 80), round(5.2 * 80))    # the figure's inches at 80 dpi
    assert duration == 50
    print(f"\n{gif.name}: {frames} frames of {size[0]} x {size[1]} px, {gif.stat().st_size} bytes")


def test_the_load_and_every_quadrotor_show_where_they_project(paper_run, paper_animation):
    gif, _ = paper_animation
    animator = anim.Animator(read_scene(paper_run))
    try:
        for k in (0, animator.frames // 2, animator.frames - 1):
            image = gif_frame(gif, k)
            colours, counts = np.unique(image.reshape(-1, 3), axis=0, return_counts=True)
            assert np.array_equal(colours[np.argmax(counts)], WHITE)    # the background
            where = animator.pixels(k)
            assert sorted(where) == ["load", "quad[1]", "quad[2]", "quad[3]", "quad[4]"]
            for body, place in where.items():
                pixel = at(image, place)
                assert np.abs(pixel - WHITE).sum() > 200, (k, body, pixel)
                assert closest(image, place, body_colour(body)) <= GIF_TOLERANCE, (k, body, pixel)
    finally:
        animator.close()


def _ring_run(folder, n: int, slack: int) -> None:
    """results.csv of n quadrotors hovering on a ring over a load turning about z; cable `slack` pulls nothing."""
    t = np.round(np.arange(11) * 0.1, 10)
    names, cols = ["time"], [t]

    def add(name, values):
        names.append(name)
        cols.append(np.broadcast_to(values, t.shape).astype(float))

    yaw = 0.3 * t
    R = np.zeros((len(t), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = np.cos(yaw), -np.sin(yaw), np.sin(yaw), np.cos(yaw), 1
    for i in range(3):
        add(f"plant.load.x[{i + 1}]", [0.0, 0.0, 1.0][i])
        for k in range(3):
            add(f"plant.load.R[{i + 1};{k + 1}]", R[:, i, k])
    for j in range(n):
        a = 2 * math.pi * j / n + 0.37   # no two cables on one line of sight
        quad = np.array([1.3 * math.cos(a), 1.3 * math.sin(a), 2.2])
        anchor = np.array([0.5 * math.cos(a), 0.5 * math.sin(a), 1.1])
        d = anchor - quad
        for i in range(3):
            add(f"plant.quad[{j + 1}].x[{i + 1}]", quad[i])
            add(f"plant.cable[{j + 1}].q[{i + 1}]", d[i] / np.linalg.norm(d))
            for k in range(3):
                add(f"plant.quad[{j + 1}].R[{i + 1};{k + 1}]", float(i == k))
        add(f"plant.quad[{j + 1}].f", 10.0)
        add(f"plant.cable[{j + 1}].l", np.linalg.norm(d))
        add(f"plant.cable[{j + 1}].tension", 0.0 if j == slack else 5.0 + j)
    folder.mkdir()
    rows = np.column_stack(cols)
    (folder / "results.csv").write_text(",".join(names) + "\n" + "\n".join(",".join(map(repr, r)) for r in rows.tolist()) + "\n")


@pytest.mark.parametrize("n", [3, 6])
def test_any_number_of_quadrotors_and_cables_coloured_by_tension(tmp_path, n):
    folder = tmp_path / f"ring{n}"
    _ring_run(folder, n, slack=1)
    rc, out, err = cli("animate", folder, "--fps", 10)
    assert rc == 0, err
    scene = read_scene(folder)
    assert scene.n == n and np.allclose(scene.size, BOX_SIZE)    # no summary: the Plant's default box
    animator = anim.Animator(scene, fps=10)
    try:
        k = animator.frames - 1
        image = gif_frame(folder / "animation.gif", k)
        for body, place in animator.pixels(k).items():
            assert closest(image, place, body_colour(body)) <= GIF_TOLERANCE, (body, at(image, place))
        # taut cables in their tension's colour at a third of the way down (below the quadrotor's cross
        # and thrust), the slack one dotted grey somewhere along its middle
        for j in range(n):
            ends = scene.quad_x[-1, j], scene.anchor[-1, j]
            along = {f: ends[0] + f * (ends[1] - ends[0]) for f in np.linspace(0.3, 0.7, 41)}
            places = animator.project(along).values()
            if j == 1:
                assert min(closest(image, p, rgb(anim.SLACK_COLOUR)) for p in places) <= GIF_TOLERANCE
            else:
                colour = np.round(np.array(animator.cmap(animator.norm(scene.tension[-1, j]))[:3]) * 255)
                off = [closest(image, p, colour) for p in places]
                assert np.median(off) <= GIF_TOLERANCE, (j, off, colour)
    finally:
        animator.close()


def test_missing_signals_are_named_with_the_patterns_to_record(paper_run, tmp_path):
    header, *rows = (paper_run / "results.csv").read_text().splitlines()
    names = header.split(",")
    keep = [i for i, c in enumerate(names) if ".quad[" not in c or ".R[" not in c]
    keep = [i for i in keep if not names[i].endswith(".tension")]
    folder = tmp_path / "partial"
    folder.mkdir()
    (folder / "results.csv").write_text("\n".join(",".join(line.split(",")[i] for i in keep)
                                                  for line in [header] + rows[:5]) + "\n")
    rc, out, err = cli("animate", folder)
    assert rc == 1 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "plant.quad[*].R[*] (missing plant.quad[1].R[1;1]" in err
    assert "plant.cable[*].tension (missing plant.cable[1].tension, plant.cable[2].tension, " in err
    assert "[record]" in err and "plant.load.x" not in err
    assert not (folder / "animation.gif").exists()


def test_bad_options_and_folders_are_refused_before_drawing(paper_run, tmp_path):
    cases = {("--fps", "0"): "--fps: must be a whole number of frames per second from 1 to 100, got 0",
             ("--speed", "0"): "--speed: must be a finite number > 0",
             ("--speed", "nan"): "--speed: must be a finite number > 0",
             ("--out", str(tmp_path / "a.avi")): "the file must end in .gif or .mp4",
             ("--out", str(tmp_path / "nowhere" / "a.gif")): "no such folder"}
    for options, message in cases.items():
        rc, _, err = cli("animate", paper_run, *options)
        assert rc == 1 and message in err and "Traceback" not in err, (options, err)
    rc, _, err = cli("animate", tmp_path / "absent")
    assert rc == 1 and f"no such results folder or file: {tmp_path / 'absent'}" in err


def test_the_box_is_the_load_size_the_run_set(tmp_path, paper_run):
    from orchestrator.run import run_scenario
    # the default box is the one whose inertia PlantParams.box() gives
    assert np.allclose(box_inertia(2.0, *BOX_SIZE), PlantParams.box().J_L)
    r = run_scenario(SCENARIOS / "paper_nominal.toml", tmp_path / "tall", ["stop_time=0.02", "plant.load.size[3]=0.5"], "direct")
    assert r.status == "ok", r.error
    scene = read_scene(r.folder)
    assert scene.size.tolist() == [1.0, 2.0, 0.5]
    for k in (0, len(scene.t) - 1):   # corners at +-size/2 along the load's own axes
        body = (scene.box_corners(k) - scene.load_x[k]) @ scene.load_R[k]
        assert np.allclose(np.abs(body), scene.size / 2, atol=1e-12)
    summary = json.loads((r.folder / "summary.json").read_text())
    summary["start_values"]["plant"]["load.size[3]"] = -1.0
    (r.folder / "summary.json").write_text(json.dumps(summary))
    rc, _, err = cli("animate", r.folder)
    assert rc == 1 and "plant.load.size[3] = -1.0 (the run's start value): must be a finite number > 0" in err


def test_the_same_run_gives_the_same_animation(paper_run, tmp_path):
    first, second = tmp_path / "a.gif", tmp_path / "b.gif"
    for path in (first, second):
        rc, _, err = cli("animate", paper_run, "--fps", 4, "--out", path)
        assert rc == 0, err
    assert first.read_bytes() == second.read_bytes()
    with Image.open(first) as im:
        assert im.n_frames == int(PAPER_SECONDS * 4) + 1


def test_speed_shows_more_simulated_time_per_frame(paper_run):
    scene = read_scene(paper_run)
    assert np.array_equal(scene.t[anim.frame_samples(scene.t, 10, 2.5)][:4], [0.0, 0.25, 0.5, 0.75])
    assert len(anim.frame_samples(scene.t, 10, 2.5)) == int(PAPER_SECONDS * 10 / 2.5) + 1


def test_mp4_through_ffmpeg(paper_run, tmp_path):
    target = tmp_path / "run.mp4"
    rc, out, err = cli("animate", paper_run, "--fps", 5, "--out", target)
    if shutil.which("ffmpeg") is None:   # the message says what to do instead
        assert rc == 1 and "writing MP4 needs ffmpeg on PATH; write a .gif instead" in err
        return
    assert rc == 0, err
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                            "stream=nb_read_frames,width,height,codec_name", "-of", "json", str(target)],
                           capture_output=True, text=True, check=True)
    stream = json.loads(probe.stdout)["streams"][0]
    assert stream["codec_name"] == "h264" and (stream["width"], stream["height"]) == (560, 416)
    assert int(stream["nb_read_frames"]) == int(PAPER_SECONDS * 5) + 1
