import sys
from pathlib import Path

# Test helpers (synthetic scenes, tiny ONNX models) live beside the tests.
sys.path.insert(0, str(Path(__file__).resolve().parent))
