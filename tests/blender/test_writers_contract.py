"""The writers' side of the loader / sampler contract: for presets drawn across the whole accepted space (the strategy
of tests/core/test_loader_sampler_contract.py), a bake writes a whole .blend, .fbx and .glb (each checked by
``formats.integrity``, as the writers themselves check their temporaries) and CSVs that read back as the samples.

Few examples (a bake and three exports take about a second each), each drawn small.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
import test_loader_sampler_contract as contract  # noqa: E402

from canned_animations.blender import bake, export  # noqa: E402
from canned_animations.formats import integrity  # noqa: E402

try:  # the samples CSV is moving from core to formats
    from canned_animations.formats import samples_csv  # noqa: E402
except ImportError:
    from canned_animations.core import samples_csv  # noqa: E402

pytestmark = pytest.mark.blender

#: Presets baked and written (each about a second: a bake, a .blend, an .fbx, a .glb and two CSVs).
EXAMPLES = 6
#: Keys and frames of a drawn preset (the exporters' time grows with the frames).
MAX_KEYS = 6
MAX_FRAMES = 400
CHECKS = {"blend": integrity.check_blend, "fbx": integrity.check_fbx, "glb": integrity.check_glb}


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(preset=contract.presets(max_keys=MAX_KEYS, max_frames=MAX_FRAMES))
def test_every_writer_writes_whole_files(preset):
    animation = contract._load(preset)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bake.bake_animation(animation, scene=bpy.context.scene)
    contract.check_samples(animation, result.samples)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        name = animation.name
        paths = {
            "fbx": export.export_fbx(out / f"{name}.fbx", [result.object]),
            "glb": export.export_glb(out / f"{name}.glb", [result.object]),
            "blend": export.save_blend(out / f"{name}.blend"),
        }
        for suffix, path in paths.items():
            assert path.stat().st_size > 0, f"{path.name} is empty"
            CHECKS[suffix](path)  # raises ValueError naming what is missing
        for variant, samples in result.samples.items():
            path = samples_csv.write_csv(samples, out / f"{name}.{variant}.csv")
            back = samples_csv.read_csv(path, name=samples.name, variant=variant, fps=samples.fps)
            for field in ("frame", "time", "location", "rotation", "scale"):
                assert np.array_equal(getattr(back, field), getattr(samples, field)), f"{path.name}: {field} differs"
        leftovers = sorted(p.name for p in out.iterdir())
        expected = sorted([f"{name}.blend", f"{name}.fbx", f"{name}.glb"] + [f"{name}.{v}.csv" for v in result.samples])
        assert leftovers == expected, f"files in the output folder: {leftovers}"
