"""Tuning of the soft contact against measured walks: the fit of its constants and sole
points (``fit``, with its least-squares ``problem`` and its ``search``), and where a tuned
contact's joint-moment error comes from (``moment_error``)."""
