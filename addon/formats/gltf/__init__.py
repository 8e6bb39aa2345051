"""Binary glTF (.glb) without Blender.

- ``container``: the one GLB container (chunks, accessors) every reader and writer uses;
- ``clips``: animation clips as plain samplers (``NativeSampler``) and writing them into a file;
- ``exact``: the core's native channels as samplers that play its curves (CUBICSPLINE, LINEAR, STEP);
- ``fixups``: repairs of the clips Blender's exporter samples (sign continuity, clip order, clock, merging).
"""
