"""Frames (RGB images of one size) into a GIF through Pillow, or an MP4 through ffmpeg.

The file appears complete or not at all (orchestrator/atomic.py). The same frames give the same
bytes: no time stamps, no encoder version in the file.
"""
from __future__ import annotations

import itertools
import shutil
import subprocess
from pathlib import Path
from typing import Callable, Iterable

from PIL import Image

from .. import atomic

FORMATS = (".gif", ".mp4")


def _gif(target: Path, fps: int, frames: Iterable[Image.Image]) -> None:
    # each frame as its own 256 colours as it comes (a quarter of the memory of RGB), so a long run's
    # frames fit in memory; Pillow stores only what changed between frames
    kept = [f.quantize(256, dither=Image.Dither.NONE) for f in frames]
    if not kept:
        raise ValueError(f"{target}: no frame to write")
    with atomic.replacing(target) as tmp:
        kept[0].save(tmp, format="GIF", save_all=True, append_images=kept[1:], duration=round(1000 / fps), loop=0)


def _mp4(target: Path, fps: int, frames: Iterable[Image.Image]) -> None:
    frames = iter(frames)
    first = next(frames, None)
    if first is None:
        raise ValueError(f"{target}: no frame to write")
    w, h = first.size
    with atomic.replacing(target) as tmp:
        command = ["ffmpeg", "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(fps),
                   "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white", "-c:v", "libx264",
                   "-pix_fmt", "yuv420p", "-map_metadata", "-1", "-fflags", "+bitexact", "-flags:v", "+bitexact",
                   "-f", "mp4", str(tmp)]
        proc = subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            try:
                for frame in itertools.chain([first], frames):
                    proc.stdin.write(frame.tobytes())
            except BrokenPipeError:
                pass   # ffmpeg stopped: its message follows
            proc.stdin.close()
            err = proc.stderr.read().decode(errors="replace").strip()
            if proc.wait() != 0:
                raise ValueError(f"{target}: ffmpeg failed: "
                                 + (err.splitlines()[-1] if err else f"exit status {proc.returncode}"))
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def writer_for(target: Path, fps: int) -> Callable[[Iterable[Image.Image]], None]:
    """write(frames) for the target's format; ValueError now for a format or tool that is missing."""
    target = Path(target)
    suffix = target.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"--out {target}: the file must end in .gif or .mp4")
    if not target.parent.is_dir():
        raise FileNotFoundError(f"--out {target}: no such folder: {target.parent}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(f"--out {target}: writing MP4 needs ffmpeg on PATH; write a .gif instead (no ffmpeg needed)")
    write = _gif if suffix == ".gif" else _mp4
    return lambda frames: write(target, fps, frames)
