"""The benchmarks' tests: benchmarks/ (outside the installed package) made importable."""

import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[2] / 'benchmarks'

if str(BENCHMARKS) not in sys.path:
    sys.path.insert(0, str(BENCHMARKS))
