"""Physics and control of cooperative load transport: plain Python, no FMI.

Every module inside this package uses relative imports only, so the FMU build can
bundle the package under a private name (see fmus/build.py).
"""
