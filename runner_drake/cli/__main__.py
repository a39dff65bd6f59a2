"""``python -m runner_drake.cli``: the runner-drake command."""

import sys

from . import main

sys.exit(main())
