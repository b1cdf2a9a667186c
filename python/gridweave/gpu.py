"""The GPU backend (Rust crate ``gridweave-gpu``, wgpu with WGSL shaders): grids rendered into
texture-array layers and interleaved by a compute pass, volumes as 3-D textures.

It runs on any Vulkan (or Metal / DX12) adapter, including Mesa's lavapipe software adapter
(Debian package ``mesa-vulkan-drivers``). The environment variable ``GRIDWEAVE_GPU_BACKENDS``
restricts the backends searched (``vulkan``, ``metal``, ``dx12``, ``gl``, ``all``, ``none``).
Without an adapter every render raises :class:`GpuError` with one clear message.

Scenes with an area light render there too: ``render(scene, backend="gpu")`` gives their soft
shadows (one hemicube shadow map per light sample, as faces in a depth texture array) and
``lights.radiosity(scene, backend="gpu")`` their instant radiosity (one per virtual point
light); the ``independent`` method stays on the CPU.

Examples
--------
>>> from gridweave import gpu
>>> gpu.check_backend("cpu")
'cpu'
>>> isinstance(gpu.available(), bool)
True
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Sequence
from typing import Any

import numpy as np

from gridweave import _native
from gridweave.errors import Error, UsageError, usage_errors
from gridweave.layout import Layout

BACKENDS: tuple[str, ...] = ("cpu", "gpu")
BACKENDS_ENV = "GRIDWEAVE_GPU_BACKENDS"


class GpuError(Error, RuntimeError):
    """No GPU adapter exists, or the device failed (the command exits 1)."""


def check_backend(backend: str) -> str:
    """Validate a ``backend=`` argument (``cpu`` or ``gpu``).

    Examples
    --------
    >>> check_backend("GPU")
    'gpu'
    """
    b = str(backend).strip().lower()
    if b not in BACKENDS:
        raise UsageError(f"unknown backend {backend!r}; use one of {', '.join(BACKENDS)}")
    return b


def add_backend_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--backend {cpu,gpu}`` to a render subcommand's parser (default ``cpu``).

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_backend_argument(p)
    >>> p.parse_args(["--backend", "gpu"]).backend
    'gpu'
    """
    parser.add_argument("--backend", type=check_backend, default="cpu", metavar="{cpu,gpu}",
                        help="render on the CPU (default) or on the GPU through wgpu (Vulkan, Metal, DX12; "
                        "`gridweave info` lists the adapters)")


def _quiet_headless() -> None:
    # Mesa's Vulkan window-system code prints "XDG_RUNTIME_DIR is invalid or not set" on
    # headless machines; an (absent) runtime directory keeps it quiet. Set only when unset.
    if sys.platform.startswith("linux") and "XDG_RUNTIME_DIR" not in os.environ:
        os.environ["XDG_RUNTIME_DIR"] = os.path.join(tempfile.gettempdir(), f"gridweave-xdg-{os.getuid()}")


def _call(f: Any, *args: Any, **kwargs: Any) -> Any:
    _quiet_headless()
    with usage_errors():
        try:
            return f(*args, **kwargs)
        except RuntimeError as e:
            raise GpuError(str(e)) from None


def adapters() -> list[dict[str, str]]:
    """Every GPU adapter found (name, backend, device_type, driver); empty if none.

    Examples
    --------
    >>> all({"name", "backend"} <= set(a) for a in adapters())
    True
    """
    return list(_call(_native.gpu_adapters))


def adapter() -> dict[str, str]:
    """The adapter a GPU render uses; raises :class:`GpuError` when there is none."""
    return dict(_call(_native.gpu_adapter))


def available() -> bool:
    """True when a GPU render can run here.

    Examples
    --------
    >>> available() in (True, False)
    True
    """
    try:
        adapter()
    except (GpuError, UsageError):
        return False
    return True


def interleave(layout: Layout, images: Sequence[np.ndarray], filter: str = "box") -> np.ndarray:
    """Interleave grid images on the GPU (the compute pass); equals the CPU interleaver bit
    for bit with the box filter.

    Parameters
    ----------
    layout : a tiled :class:`~gridweave.Layout`
    images : one (h, w, 4) float32 array per grid, in grid order (``layout.grids.sizes``)
    filter : ``box``, ``tent[:r]`` or ``gaussian[:sigma[:r]]``

    Examples
    --------
    >>> import numpy as np
    >>> from gridweave import Layout, patterns
    >>> lay = Layout(patterns.generate("sobol", 4, seed=1), tile=2, size=(4, 4))
    >>> imgs = [np.ones((int(h), int(w), 4), np.float32) for w, h in lay.grids.sizes]
    >>> out = interleave(lay, imgs) if available() else np.ones((4, 4, 4), np.float32)
    >>> out.shape, float(out.min())
    ((4, 4, 4), 1.0)
    """
    imgs = [np.ascontiguousarray(i, dtype=np.float32) for i in images]
    return _call(_native.gpu_interleave, layout.native, imgs, filter)


def render_triangles(layout: Layout, triangles: np.ndarray, colors: np.ndarray,
                     background: Sequence[float] = (0.0, 0.0, 0.0, 1.0), depth_test: bool = True,
                     filter: str = "box") -> np.ndarray:
    """Render screen-space triangles over a tiled layout on the GPU.

    Every grid of the layout is rasterized into a texture-array layer with its sub-pixel
    offset in the projection, and the layers are interleaved by the compute pass.

    Parameters
    ----------
    layout : a tiled :class:`~gridweave.Layout` (not ``independent``)
    triangles : (n, 3, 3) vertices: x, y in pixels (y down), z depth in [0, 1] (smaller nearer)
    colors : (n, 4) linear RGBA
    background : colour where nothing is hit
    depth_test : nearest triangle wins (3-D); False: painter's order, the last one wins (2-D)

    Examples
    --------
    >>> import numpy as np
    >>> from gridweave import Layout
    >>> lay = Layout.for_method("interleaved", 4, tile=2, size=(8, 8))
    >>> tri = np.array([[[0, 0, 0.5], [8, 0, 0.5], [0, 8, 0.5]]], np.float32)
    >>> img = render_triangles(lay, tri, np.array([[1, 0, 0, 1]], np.float32)) if available() else None
    >>> img is None or img.shape == (8, 8, 4)
    True
    """
    t = np.ascontiguousarray(triangles, dtype=np.float32)
    c = np.ascontiguousarray(colors, dtype=np.float32)
    bg = [float(v) for v in background]
    if len(bg) != 4:
        raise UsageError(f"background must be RGBA (4 values), got {len(bg)}")
    return _call(_native.gpu_render_triangles, layout.native, t, c, bg, bool(depth_test), filter)


def render_volume(volume: np.ndarray, lut: np.ndarray, *, spacing: Sequence[float] = (1.0, 1.0, 1.0),
                  view: Sequence[float] = (0.0, -1.0, 0.0), up: Sequence[float] | None = None,
                  size: tuple[int, int] = (512, 512), method: str = "slices", planes: int = 60,
                  offsets: Sequence[float] | np.ndarray = (0.0,), bits8: bool = False,
                  early_termination: float = 0.999) -> np.ndarray:
    """Render a volume on the GPU: slices blended back to front or the compute ray marcher.

    Parameters
    ----------
    volume : (nz, ny, nx) float32 values in [0, 1]
    lut : (L, 4) premultiplied lookup table for one plane spacing (the CPU renderer's
        ``TransferFunction::lut(Δ / min spacing)``)
    spacing, view, up, size : voxel spacing; direction from the volume centre to the eye
        (orthographic camera); image up; (W, H)
    method : ``slices`` or ``raymarch``
    planes : P, planes over the box's depth (samples per ray for the ray marcher)
    offsets : m² depth offsets in [0, 1) of the m x m pixel classes (row-major); ``(0,)``:
        plain slicing
    bits8 : composite in an 8-bit framebuffer

    Examples
    --------
    >>> import numpy as np
    >>> vol = np.full((4, 4, 4), 0.5, np.float32)
    >>> lut = np.tile(np.array([[0.1, 0.1, 0.1, 0.1]], np.float32), (16, 1))
    >>> img = render_volume(vol, lut, size=(8, 8), planes=8) if available() else np.zeros((8, 8, 4))
    >>> img.shape
    (8, 8, 4)
    """
    vol = np.ascontiguousarray(volume, dtype=np.float32)
    if vol.ndim != 3:
        raise UsageError(f"the volume must be 3-D (nz, ny, nx), got shape {vol.shape}")
    w, h = (int(s) for s in size)
    return _call(_native.gpu_render_volume, vol, [float(s) for s in spacing],
                 np.ascontiguousarray(lut, dtype=np.float32), [float(v) for v in view],
                 None if up is None else [float(u) for u in up], (w, h), method, int(planes),
                 np.asarray(offsets, dtype=np.float64).ravel(), bool(bits8), float(early_termination))
