"""Recorded walking as data: the trial every algorithm takes (``record``), the model's
motion (``trajectory``), gait events and phases (``foot_events``, ``phases``), signals over
a cycle (``cycle``), Winter's tables as value types (``winter_gait``), and the processing of
measurements (``landmarks``, ``filtering``)."""
