"""The stages as the commands run them, callable from Python: ``inverse`` and ``tune``
(options in, a result with its JSON document out), the recorded trial's inverse dynamics and
tuning (``trial``), and the demos that chain them into a report folder (``demo``,
``trial_demo``)."""
