"""Python source that makes torch unimportable, to prefix a ``python -c`` script with.

(tests/conftest.py puts this folder on sys.path.)
"""

__all__ = ["BLOCK_TORCH"]

BLOCK_TORCH = """
import sys
class BlockTorch:
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            # what an install without torch raises (the blocker's mark: "blocked")
            raise ModuleNotFoundError(f"No module named {name!r} (blocked in this test)", name=name)
        return None
sys.meta_path.insert(0, BlockTorch())
"""
