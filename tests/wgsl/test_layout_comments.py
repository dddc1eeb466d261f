"""``wgsl.layout``'s comment stripping and brace depth: the same as reading the text one
character at a time (the specification below), on random texts dense in comment marks."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu.wgsl import layout


def _strip_one_char_at_a_time(text: str) -> str:
    out, i, depth, n = [], 0, 0, len(text)
    while i < n:
        two = text[i:i + 2]
        if depth == 0 and two == "//":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif two == "/*":
            depth, i = depth + 1, i + 2
        elif depth and two == "*/":
            depth, i = depth - 1, i + 2
            out.append(" ")
        elif depth:
            i += 1
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


@pytest.mark.parametrize("seed", range(8))
def test_strip_comments_matches_the_character_scan(seed):
    rng = np.random.default_rng(seed)
    alphabet = list("/*\n a{}é")
    for _ in range(300):
        text = "".join(rng.choice(alphabet, size=int(rng.integers(0, 40))))
        assert layout._strip_comments(text) == _strip_one_char_at_a_time(text), repr(text)


def test_strip_comments_on_the_package_wgsl():
    from marschner_wgpu import wgsl

    for name in wgsl.list_files():
        text = wgsl.read(name)
        assert layout._strip_comments(text) == _strip_one_char_at_a_time(text), name


def test_brace_depth():
    text = "a{b{é}}c}"
    want = np.cumsum([{"{": 1, "}": -1}.get(c, 0) for c in text])
    np.testing.assert_array_equal(layout._brace_depth(text), want)
    assert layout._brace_depth("").shape == (0,)
