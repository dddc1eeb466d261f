"""marschner_wgpu.gpu: one device, pipeline cache, work counters, readback, error paths."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from marschner_wgpu import gpu
from marschner_wgpu.errors import DeviceError
from marschner_wgpu.testing import expect_lavapipe, lavapipe_expected

# A compute shader with an override constant: writes (index * scale) to a storage buffer.
FILL_WGSL = """
override scale: f32 = 1.0;
override count: u32 = 64u;
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(64)
fn fill(@builtin(global_invocation_id) id: vec3u) {
    if (id.x < count) { out[id.x] = f32(id.x) * scale; }
}
"""


def _subprocess_env(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("XDG_RUNTIME_DIR", None)  # gpu.py must provide one
    env.update(extra)
    return env


# --- lavapipe expectation --------------------------------------------------------------------


def test_lavapipe_in_use_where_expected():
    """Fails under CI=true / MARSCHNER_EXPECT_LAVAPIPE=1 unless the adapter is lavapipe."""
    if not lavapipe_expected():
        pytest.skip("lavapipe is required only with CI=true or MARSCHNER_EXPECT_LAVAPIPE=1")
    assert expect_lavapipe()  # raises, naming the adapter found, when it is not lavapipe
    assert gpu.is_lavapipe()


@pytest.mark.parametrize(("env", "expected"), [
    ({"CI": "true"}, True),
    ({"MARSCHNER_EXPECT_LAVAPIPE": "1"}, True),
    ({"CI": "false"}, False),
    ({}, False),
])
def test_lavapipe_expected_reads_environment(monkeypatch, env, expected):
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("MARSCHNER_EXPECT_LAVAPIPE", raising=False)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    assert lavapipe_expected() is expected


def test_expect_lavapipe_fails_on_other_adapter_when_expected(monkeypatch):
    monkeypatch.setattr(gpu, "is_lavapipe", lambda: False)
    monkeypatch.setattr(gpu, "adapter_info", lambda: {"name": "FakeGPU 9000"})
    monkeypatch.setenv("MARSCHNER_EXPECT_LAVAPIPE", "1")
    with pytest.raises(AssertionError, match="FakeGPU 9000"):
        expect_lavapipe()
    monkeypatch.delenv("MARSCHNER_EXPECT_LAVAPIPE")
    monkeypatch.delenv("CI", raising=False)
    assert expect_lavapipe() is False


# --- device -----------------------------------------------------------------------------------


def test_device_is_reused(device):
    assert gpu.get_device() is device
    assert gpu.get_device() is gpu.get_device()


def test_optional_feature_recorded(device):
    adapter_has = "float32-filterable" in gpu.get_adapter().features
    assert ("float32-filterable" in gpu.features()) == adapter_has
    assert set(gpu.features()) <= set(device.features)


def test_missing_feature_is_a_device_error(device):
    with pytest.raises(DeviceError, match="no-such-feature"):
        gpu.get_device(required_features=["no-such-feature"])


def test_adapter_info_and_limits(device):
    info = gpu.adapter_info()
    assert info["name"]
    assert info["limits"]["max-texture-dimension-2d"] >= 2048
    assert gpu.limits()["max-storage-buffer-binding-size"] > 0
    assert info["lavapipe"] == gpu.is_lavapipe()


def test_simulated_no_adapter_message():
    """A fresh process with MARSCHNER_WGPU_NO_ADAPTER=1 gets one clear DeviceError line."""
    code = ("from marschner_wgpu import gpu\n"
            "try:\n    gpu.get_device()\n"
            "except gpu.DeviceError as e:\n    print('DeviceError:', e)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_subprocess_env(MARSCHNER_WGPU_NO_ADAPTER="1"), timeout=60)
    assert proc.returncode == 0, proc.stderr
    line = proc.stdout.strip()
    assert "\n" not in line
    assert line.startswith("DeviceError: no wgpu adapter found")
    assert "mesa-vulkan-drivers" in line


# --- pipeline cache and stats ----------------------------------------------------------------


def test_compute_pipeline_cache(device):
    src = FILL_WGSL + "// source seen by this test only\n"
    gpu.stats.reset()
    a = gpu.compute_pipeline(src, "fill", {"scale": 2.0, "count": 64}, "fill test")
    b = gpu.compute_pipeline(src, "fill", {"count": 64, "scale": 2.0}, "fill test")
    c = gpu.compute_pipeline(src, "fill", {"scale": 3.0, "count": 64}, "fill test")
    assert a is b
    assert c is not a
    assert gpu.stats.pipelines_created == 2
    assert gpu.stats.shader_modules_created == 1
    assert gpu.shader_module(src, "fill test") is gpu.shader_module(src, "other label")
    assert gpu.stats.shader_modules_created == 1


def test_render_pipeline_cache(device):
    gpu.stats.reset()
    made = []

    def factory(dev):
        made.append(dev)
        return object()

    key = ("test-render", "unique-key")
    first = gpu.render_pipeline(key, factory)
    assert gpu.render_pipeline(key, factory) is first
    assert made == [device]
    assert gpu.stats.pipelines_created == 1


def _run_fill(device, n: int, scale: float) -> np.ndarray:
    import wgpu

    pipeline = gpu.compute_pipeline(FILL_WGSL, "fill", {"scale": scale, "count": n}, "fill")
    buf = device.create_buffer(label="fill output", size=n * 4,
                               usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    bind_group = device.create_bind_group(
        label="fill bind group", layout=pipeline.get_bind_group_layout(0),
        entries=[{"binding": 0, "resource": {"buffer": buf, "offset": 0, "size": n * 4}}])
    encoder = device.create_command_encoder(label="fill encoder")
    cpass = encoder.begin_compute_pass(label="fill pass")
    cpass.set_pipeline(pipeline)
    cpass.set_bind_group(0, bind_group)
    gpu.dispatch(cpass, (n + 63) // 64)
    cpass.end()
    gpu.submit(encoder.finish())
    return gpu.read_buffer(buf, np.float32)


def test_stats_count_work_that_ran(device):
    _run_fill(device, 128, 0.5)  # warm the pipeline cache
    gpu.stats.reset()
    assert gpu.stats.snapshot() == dict.fromkeys(gpu.stats.snapshot(), 0)
    out = _run_fill(device, 128, 0.5)
    np.testing.assert_array_equal(out, np.arange(128, dtype=np.float32) * 0.5)
    snap = gpu.stats.snapshot()
    assert snap["dispatches"] == 1
    assert snap["submits"] == 1
    assert snap["pipelines_created"] == 0  # cache hit
    assert snap["draws"] == 0


# --- readback -----------------------------------------------------------------------------------


@pytest.mark.parametrize(("fmt", "np_dtype"), [("rgba16float", np.float16),
                                               ("rgba32float", np.float32)])
@pytest.mark.parametrize("layers", [None, 3])
def test_read_texture_round_trip(device, fmt, np_dtype, layers):
    import wgpu

    w, h = 5, 3  # 5 texels: rows not a multiple of 256 bytes
    n_layers = layers or 1
    # Exactly representable in float16; distinct per texel, channel and layer.
    data = (np.arange(n_layers * h * w * 4, dtype=np.float32).reshape(n_layers, h, w, 4)
            * 0.25 - 7.0).astype(np_dtype)
    tex = device.create_texture(
        label=f"readback test {fmt}", size=(w, h, n_layers), format=fmt,
        usage=wgpu.TextureUsage.COPY_DST | wgpu.TextureUsage.COPY_SRC
        | wgpu.TextureUsage.TEXTURE_BINDING)
    bpr = w * 4 * np.dtype(np_dtype).itemsize
    device.queue.write_texture({"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
                               data.tobytes(), {"offset": 0, "bytes_per_row": bpr,
                                                "rows_per_image": h}, (w, h, n_layers))
    if layers is None:
        out = gpu.read_texture(tex, (w, h), fmt)
        expected = data[0]
        assert gpu.read_texture(tex).shape == (h, w, 4)  # size and format from the texture
    else:
        out = gpu.read_texture(tex, (w, h, layers), fmt)
        expected = data
        np.testing.assert_array_equal(gpu.read_texture(tex), out)
    assert out.dtype == np.float32
    assert out.shape == expected.shape
    np.testing.assert_array_equal(out, expected.astype(np.float32))


def test_read_texture_unknown_format_is_clear(device):
    import wgpu

    tex = device.create_texture(label="depth", size=(2, 2, 1), format="depth32float",
                                usage=wgpu.TextureUsage.RENDER_ATTACHMENT)
    with pytest.raises(DeviceError, match="depth32float"):
        gpu.read_texture(tex)
