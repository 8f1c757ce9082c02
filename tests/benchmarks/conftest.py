"""The benchmarks' tests: benchmarks/ (outside the installed package) made importable."""

from pathlib import Path
import sys

BENCHMARKS = Path(__file__).resolve().parents[2] / 'benchmarks'

if str(BENCHMARKS) not in sys.path:
    sys.path.insert(0, str(BENCHMARKS))
