"""The ``humanbody`` command line: ``main`` dispatches, one module per command (``urdf``,
``inverse``, ``tune``, ``simulate``, ``replay``, ``bench``, ``batch``, ``demo``), each with
``add_arguments(parser)`` and ``run(args)``: parse, call the stage of ``humanbody.pipeline``
(or ``humanbody.dataset``), print."""
