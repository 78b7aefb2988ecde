"""``python -m ros2_cli``: what ``tools/ros2_cli/bin/ros2`` runs."""

import sys

from ros2_cli.cli import main

sys.exit(main())
