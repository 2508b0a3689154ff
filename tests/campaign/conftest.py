import sys
from pathlib import Path

# Worker processes (spawn, Dask) import the test task module by name.
sys.path.insert(0, str(Path(__file__).parent))
