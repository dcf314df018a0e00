"""What the tests share that is not a fixture: builds, oracles, scenario texts, bounds and runs that
more than one test module holds a model to. tests/ is on sys.path (pyproject's pytest pythonpath)."""
