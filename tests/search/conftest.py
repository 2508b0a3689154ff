import sys
from pathlib import Path

# Worker processes (spawn) import the test task modules by name.
sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parents[1] / "campaign"))
