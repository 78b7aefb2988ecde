"""Integration tests import their helpers (graph_fixture, process_check) from this folder."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
