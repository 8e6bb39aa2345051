"""Shared test setup: the scripts' bootstrap (``blender_scripts/bootstrap.py``), as every script imports it.

It makes ``import canned_animations`` this repository's ``addon/`` (as the editable install does) and, on the pip
``bpy`` 4.2 module, empties typing's caches at exit, without which that process dies with SIGSEGV after its work.
"""

import bootstrap  # noqa: F401
