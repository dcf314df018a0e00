"""The components in C: the models behind the native FMUs (models/, each on the FMI-free API of
models/model.h) and the plant's integrator they share (plant.c, plant_kernel.h, cable.h, vec3.h).
fmus/native_build.py compiles them; the numpy code in the other packages is the oracle they are
tested against.
"""
