"""The README's Python examples run as written, and its preset example is a valid preset."""

import json
import re
from pathlib import Path

import pytest

from canned_animations.core import animation as anim
from canned_animations.core import motion

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


@pytest.mark.parametrize("code", blocks("python"))
def test_python_examples_run(code):
    exec(compile(code, "README.md", "exec"), {})


def test_there_are_examples():
    assert blocks("python") and blocks("json")


@pytest.mark.parametrize("text", blocks("json"))
def test_json_example_is_a_valid_preset(text):
    a = anim.loads(text, source="README.md")
    assert anim.to_dict(anim.loads(json.dumps(anim.to_dict(a)), source="README.md")) == anim.to_dict(a)
    samples = motion.sample(a)
    assert set(samples) == {"interpolating", "approximating"}
