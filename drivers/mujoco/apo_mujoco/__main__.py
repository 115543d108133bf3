"""``python -m apo_mujoco``: see ``cli.py``."""

import sys

from .cli import main

sys.exit(main())
