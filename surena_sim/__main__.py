"""``python -m surena_sim`` is the ``surena-sim`` program."""

import sys

from surena_sim.cli import main

sys.exit(main())
