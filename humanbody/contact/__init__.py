"""The soft ground contact: its constants (``params``), the law stated once (``law``), the
law applied along a trajectory or for one step (``forces``), its regressor form for the
tuning (``basis``), point forces as Pinocchio's ``fext`` (``joint_forces``) and the
compiled loops over the law (``kernels``)."""
