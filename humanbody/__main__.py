"""``python -m humanbody``: the command line, as the ``humanbody`` script runs it."""

import sys

from .cli.main import main

sys.exit(main())
