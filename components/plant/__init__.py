"""The load-cable-quadrotor plant: parameters, state, two elastic formulations, the reduced model."""
