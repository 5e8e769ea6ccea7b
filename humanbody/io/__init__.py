"""Reading and writing recorded trials: OpenSim's files (storage, ExternalLoads, inverse
dynamics setup, .osim models posed with the ``opensim`` package)."""
