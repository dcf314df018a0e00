"""Studies: many runs of one scenario with parameters varied, and what they show.

    sweep.py         sweep file -> cases (a grid of --set axes, and single cases)
    sweep_run.py     the cases in processes or on Dask, one results folder each, resumable
    analysis.py      the study's analyses of case results, by signal name
    report.py        `quadload study`: sweeps, analyses, report.md with a PNG and a CSV
See docs/study.md.
"""
