"""Shared test setup.

- The scripts' bootstrap (``blender_scripts/bootstrap.py``), as every script imports it: ``import canned_animations``
  is this repository's ``addon/`` (as the editable install has it) and, on the pip ``bpy`` 4.2 module, typing's
  caches are emptied at exit, without which that process dies with SIGSEGV after its work.
- With the pip ``bpy`` module loaded, the test process ends with ``os._exit`` once pytest has reported: Blender's
  shutdown at interpreter exit can deadlock (seen on 4.5: a static destructor waits on its file-closing thread) or
  crash after every test has passed, and nothing is left to do by then.
"""

import os
import sys

import bootstrap  # noqa: F401

_EXIT_STATUS = []


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS.append(int(exitstatus))


def pytest_unconfigure(config):
    bpy = sys.modules.get("bpy")
    if _EXIT_STATUS and bpy is not None and not bpy.app.binary_path:  # the pip module (the binary owns its exit)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS[-1])
