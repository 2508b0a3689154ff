import sys
from pathlib import Path

# The seeded (non-flying) episode function of the campaign tests.
sys.path.insert(0, str(Path(__file__).parents[1] / "campaign"))
