import sys
from pathlib import Path

# The reference module has a name unique to this package, so sharing sys.path is safe.
sys.path.insert(0, str(Path(__file__).parent))
