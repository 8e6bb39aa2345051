"""The generator library (core.library): its registry and parameters, the shipped presets as defaults, every
generator valid at its defaults and at the corners of its ranges, deterministic, loops that close with a C1 seam, and
presets that name a generator (expanded by the loader, refused with the house messages)."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import random
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from canned_animations.core import animation as anim
from canned_animations.core import library, motion, rotations
from canned_animations.core.library import _common

ROOT = Path(__file__).resolve().parents[2]
PRESETS = ROOT / "presets"
SCHEMA = json.loads((PRESETS / "schema.json").read_text(encoding="utf-8"))
NAMES = list(library.GENERATORS)
REQUIRED = (
    "bounce",
    "jump",
    "punch_position",
    "punch_rotation",
    "punch_scale",
    "shake_position",
    "shake_rotation",
    "spin",
    "hover",
    "pulse",
    "wobble",
    "pendulum",
    "orbit",
    "figure_eight",
    "crawl",
    "tumble",
)
#: Today's shipped presets are these generators at their defaults (the file's name, the generator's keys).
SHIPPED = {
    "bounce": "bouncing_ball",
    "pendulum": "pendulum",
    "figure_eight": "figure_eight",
    "crawl": "crawling_bug",
    "tumble": "tumbling_cube",
}
UNITS = {"m", "s", "m/s", "m/s²", "deg", "Hz", "1", ""}
RANDOM_CORNERS = 24  # corners of the parameter box drawn per generator, besides all-min, all-max and one at a time
OPEN_INSET = 1e-3  # an open bound is approached this share of the range inside
SEAM_STEP = 1e-5  # s: one-sided differences at a loop's seam
SEAM_C1_RTOL = 2e-3  # |velocity jump| at the seam / top speed (a C1 curve's one-sided differences differ by a * step)
SEAM_RATE_TOL = 1e-3  # rad/s or 1/s: angular and scale velocity jumps at the seam


def corner_values(param: library.Param) -> tuple:
    if param.kind is bool:
        return (False, True)
    inset = OPEN_INSET * (param.maximum - param.minimum)
    low = param.minimum + inset if param.open_min else param.minimum
    high = param.maximum - inset if param.open_max else param.maximum
    return (low, high)


def corners(generator: library.Generator) -> list[dict]:
    names = [p.name for p in generator.params]
    ends = [corner_values(p) for p in generator.params]
    chosen = [dict(zip(names, (e[0] for e in ends), strict=True)), dict(zip(names, (e[1] for e in ends), strict=True))]
    chosen += [{p.name: v} for p, e in zip(generator.params, ends, strict=True) for v in e]
    every = list(itertools.product(*ends))
    random.Random(generator.name).shuffle(every)
    chosen += [dict(zip(names, c, strict=True)) for c in every[:RANDOM_CORNERS]]
    return chosen


# --------------------------------------------------------------------------------------------------------------------
# the registry


def test_the_registry_has_every_generator_in_gallery_order():
    assert len(library.GENERATORS) >= 14
    assert [n for n in NAMES if n in REQUIRED] == list(REQUIRED)
    assert all(library.get(n).name == n for n in NAMES)


def test_an_unknown_generator_is_refused_listing_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown generator 'bonce' \(valid: bounce, jump, .*tumble\)"):
        library.get("bonce")


@pytest.mark.parametrize("name", NAMES)
def test_every_parameter_is_typed_documented_and_in_range(name):
    generator = library.get(name)
    assert len(generator.description) > 40
    for p in generator.params:
        assert p.kind in (float, int, bool) and type(p.default) is p.kind, p.name
        assert p.unit in UNITS and len(p.description) > 10, p.name
        assert p.check(p.default, p.name) == p.default
        if p.kind is not bool:
            assert p.minimum < p.maximum
            assert (p.open_min and p.default > p.minimum) or p.default >= p.minimum
    assert generator.defaults() == {p.name: p.default for p in generator.params}


def test_param_check_messages_name_the_range_and_the_type():
    restitution = library.get("bounce").param("restitution")
    with pytest.raises(library.ParamError) as caught:
        restitution.check(1.5, "params.restitution")
    assert str(caught.value) == "params.restitution: must be in (0, 1), got 1.5"
    for bad, reason in (
        (0, "must be in (0, 1), got 0"),  # an open bound is refused
        ("0.5", "must be a number, got a string"),
        (True, "must be a number, got true"),
        (math.nan, "must be finite (no NaN or infinity)"),
    ):
        with pytest.raises(ValueError, match=re.escape(reason)):
            restitution.check(bad, "params.restitution")
    height = library.get("bounce").param("height")
    assert height.check(0.05, "h") == 0.05 and height.check(20, "h") == 20.0 and type(height.check(3, "h")) is float
    with pytest.raises(ValueError, match=re.escape("params.height: must be in [0.05, 20] m, got 30")):
        height.check(30, "params.height")
    bounces = library.get("bounce").param("bounces")
    assert bounces.check(3.0, "b") == 3 and type(bounces.check(3.0, "b")) is int
    with pytest.raises(ValueError, match="must be a whole number, got 2.5"):
        bounces.check(2.5, "params.bounces")
    fade = library.get("shake_position").param("fade_out")
    with pytest.raises(ValueError, match="must be true or false, got 1"):
        fade.check(1, "params.fade_out")


def test_a_param_refuses_a_default_out_of_its_own_range():
    with pytest.raises(ValueError, match="must be in"):
        library.Param("x", float, 2.0, 0.0, 1.0, "m", "a bad default")
    with pytest.raises(ValueError, match="kind"):
        library.Param("x", str, "a", "a", "b", "", "not a kind")


@pytest.mark.parametrize(("generator", "file"), SHIPPED.items())
def test_the_shipped_presets_are_the_defaults(generator, file):
    shipped = json.loads((PRESETS / f"{file}.json").read_text(encoding="utf-8"))
    assert library.SHIPPED[file] is library.get(generator)  # the table make_presets writes the files from
    assert library.get(generator).preset(name=file) == shipped
    assert library.shipped_preset(file) == shipped
    assert library.get(generator).preset()["name"] == generator


def test_the_other_shipped_presets_are_fixed_and_an_unknown_one_is_refused():
    made = {file for file, source in library.SHIPPED.items() if isinstance(source, library.Generator)}
    assert made == set(SHIPPED.values())  # the rest are fixed presets (core.library.fixed)
    with pytest.raises(
        ValueError, match=r"unknown shipped preset 'pong' \(valid: bouncing_ball, .*crawling_bug_stumble\)"
    ):
        library.shipped_preset("pong")


# --------------------------------------------------------------------------------------------------------------------
# every generator


@pytest.mark.parametrize("name", NAMES)
def test_defaults_give_a_valid_canonical_preset(name):
    generator = library.get(name)
    data = generator.preset()
    animation = anim.from_dict(data, source=name)
    assert animation.name == name and len(animation.description) > 80
    assert anim.to_dict(animation) == data  # written out in full, as the loader would write it
    jsonschema.Draft202012Validator(SCHEMA).validate(data)
    assert generator.animation(source=name) == animation


@pytest.mark.parametrize("name", NAMES)
def test_every_corner_of_the_ranges_loads_compiles_and_samples(name):
    generator = library.get(name)
    for params in corners(generator):
        animation = generator.animation(params)
        samples = motion.compile(animation).sample_frames()
        for s in samples.values():
            assert np.isfinite(s.location).all() and np.isfinite(s.rotation).all() and np.isfinite(s.scale).all()


@pytest.mark.parametrize("name", NAMES)
def test_generators_are_deterministic(name):
    generator = library.get(name)
    first, second = (json.dumps(generator.preset(c)) for c in ({}, {}))
    assert first == second
    far = corners(generator)[1]
    assert json.dumps(generator.preset(far)) == json.dumps(generator.preset(dict(far)))


#: sha256 of ``json.dumps(generator.preset(params), sort_keys=True)``: each generator at its defaults, and the random
#: ones at seeds 0 and 7 (``(name, seed)``).
GOLDEN = {
    "bounce": "dbf2c16b9b4906b5d687a34f84f53373063e71a1caddda5b862b6a77fe3b3b11",
    "jump": "11009b9242feb0c7598ed19a9a08b2191cef29aa999ab8862b9822cd9ffda96e",
    "punch_position": "480022571d91d08b04b4803758130c0b77d01414fd3634696061015d24dc154e",
    "punch_rotation": "30cf7180f2bbbe8e7e3d9f380d391e1f87c63088c319da43088418f5a49c9b7b",
    "punch_scale": "16e07125321d12f7088c04733f051a9751fa4866a2be1eb41e1a4779f9fad653",
    "shake_position": "83a27648d9aa6d0ad48ae04302973ec42bc2fa7252194d0f651383c68fd07b6c",
    "shake_rotation": "63c6e1ecb38f505220180acf966c6f129c765933bd8915fe928322951101122b",
    "spin": "f191ae1178b777ce0f1e73b73c741273ade354b0c59748af83c2a91744de92b9",
    "hover": "3d7cca71886da1a352e0cfbfecc9f03951e8448400a43ecab693c87b84360b59",
    "pulse": "4c1cac4cc89ad425ff077130fd1d90a4e48e511c483cb92d19bd76dafc121484",
    "wobble": "9c8b0e2c6d2a4cb06e6642f764cdb2bb1a45b4957ef91487674589ad401179e9",
    "pendulum": "3b7f209aa78b45e8678516be298d17c0723242e19737dae9d72d756685a41bac",
    "orbit": "962c14672a1247f0bad487c9769b73a6c6aacd6cf6cab143a0567574c793c37d",
    "figure_eight": "f33f3b5c1c9e7f5a78a68fb9dc771974b6fa3f1f9a3726025063092340e011cc",
    "crawl": "10c190d321edd2416452cc20f91b872076a28fe030df18bed61016b42934d224",
    "tumble": "f10e029c8f8e58941494f07b24f9e269d13cfceaae95d6a4b918a490a2cd4332",
    ("shake_position", 0): "83a27648d9aa6d0ad48ae04302973ec42bc2fa7252194d0f651383c68fd07b6c",
    ("shake_position", 7): "b4133b2d50eacaf827ef32d760580a31fb2fd44da1c008ff9a95991366bf6578",
    ("shake_rotation", 0): "63c6e1ecb38f505220180acf966c6f129c765933bd8915fe928322951101122b",
    ("shake_rotation", 7): "89f5b5fac71d1ce709af97305ef2090b7b073b6984dd7685acc9679a8854f65c",
}
SEEDED = [name for name in NAMES if any(p.name == "seed" for p in library.get(name).params)]


def preset_digest(name: str, params: dict) -> str:
    return hashlib.sha256(json.dumps(library.get(name).preset(params), sort_keys=True).encode()).hexdigest()


def test_every_generator_has_its_golden_values():
    assert set(GOLDEN) == {*NAMES, *((name, seed) for name in SEEDED for seed in (0, 7))}


@pytest.mark.parametrize("case", list(GOLDEN), ids=str)
def test_generators_give_their_golden_presets(case):
    """Each generator's preset, bit for bit, as it was when :data:`GOLDEN` was recorded: a generator whose output
    changes fails here. A deliberate change (a new default, a better key) updates its value in :data:`GOLDEN`, printed
    by ``preset_digest(name, params)``, in the same commit. (json's float repr is exact: the digests differ only where
    the numbers do, e.g. a libm whose sin differs in the last bit.)"""
    name, params = (case, {}) if isinstance(case, str) else (case[0], {"seed": case[1]})
    assert preset_digest(name, params) == GOLDEN[case]


@pytest.mark.parametrize("name", ["shake_position", "shake_rotation"])
def test_a_seed_gives_its_own_keys_bit_for_bit(name):
    generator = library.get(name)
    keys = {seed: generator.preset({"seed": seed})["keys"] for seed in (0, 1, 2**31 - 1)}
    assert keys[0] == generator.preset({"seed": 0})["keys"]
    assert keys[0] != keys[1] != keys[2**31 - 1] != keys[0]
    offsets = [k.get("location") if name == "shake_position" else k["rotation"]["euler"] for k in keys[0]]
    assert offsets[0] == offsets[-1]  # returns to the start


def splitmix64(seed: int, stream: int, count: int) -> list[float]:
    """SplitMix64 in plain Python integers (Steele, Lea & Flood 2014; Vigna's reference code), as an oracle."""
    mask = 2**64 - 1
    state = (seed * 0x9E3779B97F4A7C15 + (stream + 1) * 0xD1B54A32D192ED03) & mask
    out = []
    for _ in range(count):
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        z ^= z >> 31
        out.append((z >> 11) * 2.0**-53)
    return out


def test_the_random_stream_is_splitmix64_on_every_numpy():
    for seed, stream in ((0, 0), (1, 1), (2**31 - 1, 0)):
        assert _common.uniform(seed, stream, 50).tolist() == splitmix64(seed, stream, 50)
    u = _common.uniform(7, 0, 100_000)
    assert u.min() >= 0 and u.max() < 1 and abs(u.mean() - 0.5) < 0.01  # uniform on [0, 1)


LOOPS = [n for n in NAMES if library.get(n).animation().closed]


def test_the_loops_are_the_ones_that_should_loop():
    assert set(LOOPS) >= {"spin", "hover", "pulse", "pendulum", "orbit", "figure_eight", "crawl"}


def one_sided_rates(compiled: motion.Motion) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """Per channel: the rate just before the seam, just after the start (one-sided differences over SEAM_STEP) and
    what a C1 curve's two differences may differ by: its largest second derivative (from the frames) times twice
    the step. Location: velocity; rotation: body angular velocity; scale: its rate."""
    animation = compiled.animation
    t0, t1 = animation.keys[0].time, animation.keys[-1].time
    at = compiled.sample(np.array([t0, t0 + SEAM_STEP, t1 - SEAM_STEP, t1]))["interpolating"]
    frames = compiled.sample_frames()["interpolating"]
    dt = 1 / animation.fps

    def spin(a, b):
        return 2 * rotations.log(rotations.multiply(rotations.conjugate(a), b))[1:] / SEAM_STEP

    def slack(values):
        rates = np.diff(values, axis=0) / dt
        return 2 * SEAM_STEP * float(np.abs(np.diff(rates, axis=0)).max(initial=0.0)) / dt + SEAM_RATE_TOL

    q = at.rotation
    pairs = zip(frames.rotation[:-1], frames.rotation[1:], strict=True)
    turn = np.array([spin(a, b) * SEAM_STEP / dt for a, b in pairs])
    return {
        "location": (
            (at.location[3] - at.location[2]) / SEAM_STEP,
            (at.location[1] - at.location[0]) / SEAM_STEP,
            slack(frames.location),
        ),
        "rotation": (spin(q[2], q[3]), spin(q[0], q[1]), slack(np.cumsum(turn, axis=0) * dt)),
        "scale": (
            (at.scale[3] - at.scale[2]) / SEAM_STEP,
            (at.scale[1] - at.scale[0]) / SEAM_STEP,
            slack(frames.scale),
        ),
    }


@pytest.mark.parametrize("name", LOOPS)
def test_loops_close_with_the_first_pose_and_a_c1_seam(name):
    generator = library.get(name)
    for params in [{}, *corners(generator)[:2]]:
        animation = generator.animation(params)
        first, last = animation.keys[0], animation.keys[-1]
        assert first.location == last.location and first.scale == last.scale
        assert rotations.angle_between(np.array(first.rotation), np.array(last.rotation)) <= 1e-9
        rates = one_sided_rates(motion.compile(animation))
        channels = ["location", "scale", "rotation"]
        if animation.rotation_mode == "follow_path" and animation.interpolating != "natural":
            # the heading follows the path's tangent: continuous, but its rate jumps with the curvature at every key
            # of a C1 family (the crawl's catmull_rom), the seam no more than the others
            channels.remove("rotation")
        for channel in channels:
            before, after, slack = rates[channel]
            assert np.abs(before - after).max() <= slack, (name, params, channel, before, after)


def test_the_seam_check_sees_a_kink():
    """The C1 check is not vacuous: hover with its last segment straight (a chord) has a corner at the seam."""
    data = library.get("hover").preset()
    for key in data["keys"][-2:]:
        key.pop("velocity")
    data["keys"][-2]["interpolation"] = "linear"
    before, after, slack = one_sided_rates(motion.compile(anim.from_dict(data)))["location"]
    assert np.abs(before - after).max() > 10 * slack


# --------------------------------------------------------------------------------------------------------------------
# presets that name a generator


TALL = {
    "format": "canned-animation",
    "version": 2,
    "name": "tall_bounce",
    "generator": "bounce",
    "params": {"height": 3, "restitution": 0.6},
}


def test_a_preset_naming_a_generator_loads_as_its_keys(tmp_path):
    want = library.get("bounce").animation({"height": 3, "restitution": 0.6}, name="tall_bounce")
    path = tmp_path / "tall_bounce.json"
    path.write_text(json.dumps(TALL), encoding="utf-8")
    for loaded in (anim.load(path), anim.loads(json.dumps(TALL), source="x"), anim.from_dict(dict(TALL))):
        assert loaded.name == "tall_bounce"
        assert loaded.keys == want.keys and anim.to_dict(loaded) == anim.to_dict(want)
    assert anim.load(path).source == str(path)
    unnamed = anim.from_dict({k: v for k, v in TALL.items() if k != "name"})
    assert unnamed.name == "bounce"
    described = anim.from_dict(TALL | {"description": "my own words"})
    assert described.description == "my own words"
    plain = anim.from_dict({"format": "canned-animation", "version": 2, "generator": "spin"})
    assert plain.keys == library.get("spin").animation().keys


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"params": {"height": 3, "restitution": 1.5}}, "F.json: params.restitution: must be in (0, 1), got 1.5"),
        ({"params": {"hieght": 3}}, "F.json: params.hieght: unknown parameter of bounce (valid: height, bounces,"),
        ({"params": {"bounces": 2.5}}, "F.json: params.bounces: must be a whole number, got 2.5"),
        ({"params": {"squash": "none"}}, "F.json: params.squash: must be a number, got a string"),
        ({"params": [1]}, "F.json: params: must be a JSON object, got a list"),
        ({"generator": "bonce"}, "F.json: generator: unknown generator 'bonce' (valid: bounce, jump,"),
        ({"generator": 3}, "F.json: generator: must be a string, got a number"),
        ({"version": 1}, "F.json: version: a preset that names a generator needs format version 2, got 1"),
        ({"format": "other"}, "F.json: format: must be 'canned-animation'"),
        ({"keys": []}, "F.json: keys: a preset that names a generator takes only format, version, name,"),
        ({"fps": 30}, "F.json: fps: a preset that names a generator takes only"),
        ({"name": "Tall Bounce"}, "F.json: name: 'Tall Bounce' must match [a-z0-9_]+"),
        ({"description": 5}, "F.json: description: must be a string, got a number"),
    ],
)
def test_a_bad_generator_preset_is_refused_at_its_field(change, message):
    with pytest.raises(anim.PresetError) as caught:
        anim.from_dict(TALL | change, source="F.json")
    assert str(caught.value).startswith(message), str(caught.value)


def test_a_generator_preset_refuses_repeated_and_huge_params():
    text = '{"format": "canned-animation", "version": 2, "generator": "bounce", "params": {"height": 1, "height": 2}}'
    with pytest.raises(anim.PresetError, match=r"F: params.height: given more than once"):
        anim.loads(text, source="F")
    huge = '{"format": "canned-animation", "version": 2, "generator": "bounce", "params": {"bounces": 1%s}}' % (
        "0" * 60
    )
    with pytest.raises(anim.PresetError, match=r"F: params.bounces: an integer of 61 digits is far too large"):
        anim.loads(huge, source="F")


def test_the_schema_knows_generator_presets():
    validator = jsonschema.Draft202012Validator(SCHEMA)
    assert not list(validator.iter_errors(TALL))
    for name in NAMES:
        params = {p.name: corner_values(p)[1] for p in library.get(name).params}
        assert not list(
            validator.iter_errors({"format": "canned-animation", "version": 2, "generator": name, "params": params})
        )
    for bad in (
        TALL | {"params": {"restitution": 1.0}},  # an open bound
        TALL | {"params": {"hieght": 3}},
        TALL | {"params": {"bounces": 2.5}},
        TALL | {"generator": "bonce"},
        TALL | {"version": 1},
        TALL | {"keys": []},
    ):
        assert list(validator.iter_errors(bad)), bad
