"""Controllers, reference trajectories and disturbances of the load transport (docs/control.md).

Blocks: reference.Reference, load_block.LoadController(n), attitude.AttitudeController,
disturbance.Disturbance. The laws behind them (load.LoadLaw, attitude.AttitudeLaw) work on numpy
arrays and are usable without the blocks; ideal.IdealLoop closes the load loop on the reduced model.
"""
