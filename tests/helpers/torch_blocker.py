"""Python source that makes torch unimportable, to prefix a ``python -c`` script with.

(tests/conftest.py puts this folder on sys.path.)
"""

from import_blocker import block_source

__all__ = ["BLOCK_TORCH"]

BLOCK_TORCH = block_source("torch")
