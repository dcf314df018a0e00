"""The command line and what it shows of a run; none of the master depends on this package.

    cli.py           the `quadload` command (also `python -m orchestrator`)
    progress.py      the progress bars of `quadload run` and `quadload study`
    plot.py          `quadload plot`: one panel per signal group
    figures.py       the paper's figures of a paper run
    report.py        `--report`: one HTML page of a run (figures, animation, summary, warnings)
    animate.py, scene.py, video.py   the 3D animation: the scene from the results, frames, the file
    info.py          `quadload info`: an FMU's variables
    demo.py          Plant.fmu alone in FMPy, with a thrust pulse
"""
