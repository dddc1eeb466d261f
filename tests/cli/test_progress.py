"""The progress line (``cli.progress``): drawn only on a terminal, silenced by ``--quiet``,
finished before any error line; no ``\\r`` ever reaches a file or a pipe.

The CLI cases replace the Renderer with a fake that draws nothing, so they need no GPU."""

from __future__ import annotations

import io
import types

import numpy as np
import pytest

from marschner_wgpu import cli
from marschner_wgpu.cli.progress import Progress

SMALL = ["--set", "render.width=16", "--set", "render.height=16", "--set", "hair.strands=10"]


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_bar_on_a_terminal_ends_with_a_newline():
    tty = FakeTTY()
    with Progress("render", total=4, stream=tty) as bar:
        for i in range(5):
            bar.update(i)
    text = tty.getvalue()
    assert text.startswith("\rrender [") and text.endswith("] 4/4\n")
    assert text.count("\r") == 5 and text.count("\n") == 1


def test_stage_line_is_wiped_and_padded():
    tty = FakeTTY()
    with Progress("render", stream=tty) as p:
        p.stage("loading hair")
        p.stage("go")
    text = tty.getvalue()
    assert text.startswith("\rrender: loading hair…")
    # the shorter line covers the longer one, and the end leaves an empty line behind
    assert "\rrender: go…" + " " * (len("render: loading hair…") - len("render: go…")) in text
    assert text.endswith("\r") and "\n" not in text


@pytest.mark.parametrize("stream", [io.StringIO(), FakeTTY()])
def test_nothing_on_a_pipe_or_when_quiet(stream):
    enabled = not isinstance(stream, FakeTTY)  # the pipe is enabled but not a terminal
    with Progress("render", total=3, stream=stream, enabled=enabled) as bar:
        bar.stage("loading")
        bar.update(1)
    assert stream.getvalue() == ""


class _FakeRenderer:
    """Draws nothing; ``fail_at`` frame raises ``error``."""

    fail_at: int | None = None
    error: BaseException = KeyboardInterrupt()

    def __init__(self, *args, **kwargs):
        self.frames = 0

    def load_hair(self, scene):
        from marschner_wgpu.scene import scene_hair_model

        return scene_hair_model(scene)

    def render_hair(self, model, scene, *, hdr=True, plan=None):
        if self.frames == self.fail_at:
            raise self.error
        self.frames += 1
        r = scene.render
        return types.SimpleNamespace(
            image=np.zeros((r.height, r.width, 4), np.uint8),
            hdr=np.zeros((r.height, r.width, 4), np.float32) if hdr else None,
            timings={"total": 1.0})


@pytest.fixture
def fake_render(monkeypatch):
    from marschner_wgpu import gpu, render

    monkeypatch.setattr(gpu, "get_device", lambda *a, **k: object())
    monkeypatch.setattr(render, "Renderer", _FakeRenderer)
    monkeypatch.setattr(_FakeRenderer, "fail_at", None)
    return _FakeRenderer


def _run(monkeypatch, stderr, argv):
    out = io.StringIO()
    monkeypatch.setattr("sys.stderr", stderr)
    monkeypatch.setattr("sys.stdout", out)
    code = cli.main(argv)
    return code, out.getvalue(), stderr.getvalue()


def test_turntable_bar_on_a_terminal(fake_render, monkeypatch, tmp_path):
    code, out, err = _run(monkeypatch, FakeTTY(), ["render", *SMALL, "--turntable", "3",
                                                   "-o", str(tmp_path / "t.gif")])
    assert code == 0, err
    assert err.count("\rrender [") >= 4 and err.endswith("] 3/3\n"), err
    assert out.startswith(f"wrote {tmp_path / 't.gif'} (3 frames)")


def test_turntable_into_a_pipe_writes_no_carriage_returns(fake_render, monkeypatch, tmp_path):
    code, out, err = _run(monkeypatch, io.StringIO(), ["render", *SMALL, "--turntable", "3",
                                                       "-o", str(tmp_path / "t.gif")])
    assert code == 0 and err == "" and "\r" not in out


def test_quiet_draws_nothing_even_on_a_terminal(fake_render, monkeypatch, tmp_path):
    code, out, err = _run(monkeypatch, FakeTTY(), ["render", *SMALL, "--quiet", "--turntable",
                                                   "2", "-o", str(tmp_path / "t.gif")])
    assert (code, out, err) == (0, "", "")
    assert (tmp_path / "t.gif").is_file()


def test_single_render_stage_line_is_wiped(fake_render, monkeypatch, tmp_path):
    code, out, err = _run(monkeypatch, FakeTTY(), ["render", *SMALL, "-o",
                                                   str(tmp_path / "o.png")])
    assert code == 0, err
    assert "\rrender: loading hair…" in err and "\rrender: rendering 16×16…" in err
    assert err.endswith("\r") and "\n" not in err  # nothing left on the terminal line
    assert out.startswith(f"wrote {tmp_path / 'o.png'} (16×16")


@pytest.mark.parametrize(("error", "message"), [
    (KeyboardInterrupt(), "marschner-wgpu: interrupted\n"),
    (OSError(28, "No space left on device (simulated)"),
     "marschner-wgpu: error: No space left on device (simulated)\n"),
])
def test_error_starts_on_its_own_line_after_the_bar(fake_render, monkeypatch, tmp_path,
                                                    error, message):
    monkeypatch.setattr(fake_render, "fail_at", 1)
    monkeypatch.setattr(fake_render, "error", error)
    code, out, err = _run(monkeypatch, FakeTTY(), ["render", *SMALL, "--turntable", "3",
                                                   "-o", str(tmp_path / "t.gif")])
    assert code == (130 if isinstance(error, KeyboardInterrupt) else 2)
    bar, _, last = err.rpartition("\n" + message.rstrip("\n"))
    assert last == "\n" and "\rrender [" in bar and bar.endswith("1/3"), repr(err)
    assert not (tmp_path / "t.gif").exists()
