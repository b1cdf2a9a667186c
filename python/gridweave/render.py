"""Rendering triangle scenes with the three methods (accumulation, interleaved, independent)
at equal samples per pixel, and their references.

Scenes are 2-D drawings of flat-coloured triangles (``siemens-star``, ``picket-fence``,
``checkerboard``, ``rings``, ...), moving scenes (``wheel``, ``moving-fence``) and 3-D meshes
(``cubes``, ``dof``, OBJ files, JSON scene files). The scan conversion, the per-sample
renderer and the analytic reference live in Rust (``gridweave::raster``); this module wraps
them.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from gridweave import _native, checks
from gridweave.errors import UsageError, usage_errors
from gridweave.io.atomic import STDIO, input_path
from gridweave.layout import MAX_PIXELS as MAX_PIXELS  # the largest image a render accepts (re-exported)
from gridweave.layout import METHODS, parse_size

#: A progress callback of long native calls: ``progress(done, total)`` in units of work
#: (grids, image rows), called from the calling thread about every 50 ms.
Progress = Callable[[int, int], object]

SceneLike = "Scene | str | os.PathLike[str]"


def builtin_scenes() -> dict[str, str]:
    """Built-in scene names and their descriptions.

    Examples
    --------
    >>> "siemens-star" in builtin_scenes()
    True
    """
    return dict(_native.builtin_scenes())


class Scene:
    """A scene: a built-in, a ``.json`` scene file or an ``.obj`` mesh.

    A scene file may name meshes (``"obj"``) only inside its own folder unless
    ``allow_external=True``.

    Examples
    --------
    >>> s = Scene("wheel")
    >>> s.name, s.motion, s.dims
    ('wheel', True, 3)
    """

    def __init__(self, source: Scene | str | os.PathLike[str], allow_external: bool = False) -> None:
        if isinstance(source, Scene):
            self._n = source._n
            return
        text = os.fspath(source)
        if text == STDIO:  # a scene or mesh on standard input (mesh paths in a JSON scene must be absolute)
            with input_path(text, {b"{": ".json", b"ply": ".ply", b"": ".obj"}) as tmp:
                self._n = Scene(tmp)._n
            return
        path = Path(text)
        with usage_errors():
            if path.suffix.lower() in (".json", ".obj", ".ply") or path.exists():
                if not path.exists():
                    raise FileNotFoundError(f"scene file not found: {text}")
                self._n = _native.NativeScene.from_file(str(path), bool(allow_external))
            else:
                self._n = _native.NativeScene.builtin(text)

    @property
    def native(self) -> object:
        """The Rust scene."""
        return self._n

    @property
    def name(self) -> str:
        """Built-in name or file stem."""
        return self._n.name

    @property
    def flat(self) -> bool:
        """True for 2-D drawings (painter's order), False for 3-D scenes (z-buffer)."""
        return self._n.flat

    @property
    def motion(self) -> bool:
        """True when something moves over the shutter interval."""
        return self._n.motion

    @property
    def lens(self) -> bool:
        """True when the camera has an aperture (depth of field)."""
        return self._n.lens

    @property
    def dims(self) -> int:
        """Sample dimensions a render needs: 2 (x, y), 3 (+ time) or 5 (+ lens u, v)."""
        return self._n.dims

    @property
    def triangle_count(self) -> int:
        """Number of triangles."""
        return self._n.triangle_count

    @property
    def lit(self) -> bool:
        """True when an area light lights the scene (soft shadows, :func:`gridweave.radiosity`)."""
        return _native.area_light(self._n) is not None

    @property
    def exact_reference(self) -> bool:
        """True when :func:`reference` is exact (static 2-D scenes)."""
        return self.flat and not self.motion

    def screen_triangles(
        self, size: tuple[int, int] | str = (512, 512), time: float = 0.5,
        lens: tuple[float, float] = (0.5, 0.5),
    ) -> tuple[np.ndarray, np.ndarray]:
        """Triangles in draw order projected to pixels: ((n, 3, 3) x, y, depth; (n, 4) RGBA).

        Examples
        --------
        >>> p, c = Scene("siemens-star").screen_triangles((64, 64))
        >>> p.shape, c.shape
        ((64, 3, 3), (64, 4))
        """
        return self._n.screen_triangles(parse_size(size), float(time), (float(lens[0]), float(lens[1])))

    def __repr__(self) -> str:
        kind = "2-D" if self.flat else "3-D"
        return f"Scene({self.name!r}, {kind}, {self.triangle_count} triangles)"


#: Largest number of samples per pixel of a render.
MAX_SPP: int = 1 << 16


def check_tile(tile: float, size: tuple[int, int]) -> None:
    """Refuse an interleaved tile larger than the image: its basis holds spp * tile^2 points
    (the work grows with the square of the tile) and the points beyond the image sample no
    pixel; a tile as large as the image is already uncorrelated sampling.

    Examples
    --------
    >>> check_tile(64, (64, 32))
    >>> check_tile(65, (64, 32))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridweave.errors.UsageError: the tile 65 is larger than the 64x32 image; use at most 64 ...
    """
    side = max(size)
    if tile > side:
        raise UsageError(f"the tile {tile:g} is larger than the {size[0]}x{size[1]} image; use at most {side} "
                         "(a tile as large as the image is already uncorrelated sampling)")


def default_pattern(method: str) -> str:
    """The basis pattern a method renders with unless told otherwise: ``interleaved-bn`` (made
    for interleaving, lower visible and pixel error than blue noise at 4 and 16 spp, see
    docs/BENCHMARKS.md) for interleaved tiles, ``blue-noise`` for the others.

    Examples
    --------
    >>> default_pattern("interleaved"), default_pattern("accumulation")
    ('interleaved-bn', 'blue-noise')
    """
    return "interleaved-bn" if method == "interleaved" else "blue-noise"


def render(
    scene: Scene | str | os.PathLike[str],
    method: str = "interleaved",
    spp: int = 4,
    tile: float = 2,
    pattern: str | None = None,
    size: tuple[int, int] | str = (512, 512),
    seed: int = 0,
    filter: str = "box",  # noqa: A002 - the name the command and the core use
    backend: str = "cpu",
    progress: Progress | None = None,
) -> np.ndarray:
    """Render a scene: ``(H, W, 4)`` float32 linear RGBA.

    ``progress(done, total)``, if given, is called about every 50 ms while the native render
    runs; Ctrl-C stops the render within a grid or an image row (``KeyboardInterrupt``).

    ``backend="gpu"`` renders the grids through wgpu (texture-array layers and a compute
    interleave pass, :mod:`gridweave.gpu`); it raises :class:`gridweave.gpu.GpuError` when no
    adapter exists, and does not take the ``independent`` method (no regular grids). Scenes
    with an area light get their soft shadows there too: one hemicube shadow map per light
    sample, as layers of a depth texture array (``docs/lights.md``).

    ``accumulation`` renders ``spp`` regular grids (one pattern in every pixel),
    ``interleaved`` renders ``spp * tile**2`` grids of a basis pattern on a ``tile x tile``
    tile and interleaves them, ``independent`` gives every pixel its own pattern and renders
    sample by sample. Moving and thin-lens scenes get a 3-D (x, y, t) or 5-D (x, y, t, u, v)
    basis pattern. ``filter``: ``box``, ``tent[:radius]`` or ``gaussian[:sigma[:radius]]``
    (weighted filters reach into neighbouring pixels; not for ``independent``).

    Examples
    --------
    >>> img = render("siemens-star", spp=4, size=(32, 32))
    >>> img.shape, img.dtype.name
    ((32, 32, 4), 'float32')
    >>> bool(abs(img[..., 0].mean() - 0.5) < 0.05)
    True
    """
    s = Scene(scene)
    if method not in METHODS:
        raise UsageError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    pattern = default_pattern(method) if pattern is None else pattern
    spp = checks.integer("samples per pixel", spp, 1, MAX_SPP)
    t = checks.real("the tile", tile, 0, lo_open=True)
    seed = checks.seed(seed)
    w, h = parse_size(size)
    if method == "interleaved":
        check_tile(t, (w, h))
    from gridweave import gpu

    backend = gpu.check_backend(backend)
    if backend == "gpu":
        return gpu._call(_native.render_scene, s.native, method, pattern, spp, t, (w, h), seed, filter,
                         None, "gpu")
    with usage_errors():
        return _native.render_scene(s.native, method, pattern, spp, t, (w, h), seed, filter, progress=progress)


def reference(
    scene: Scene | str | os.PathLike[str],
    size: tuple[int, int] | str = (512, 512),
    spp: int | None = None,
    progress: Progress | None = None,
) -> np.ndarray:
    """The reference image of a scene, ``(H, W, 4)`` float32.

    Static 2-D scenes: the exact box-filtered area coverage of every pixel, computed
    analytically (each triangle clipped to each pixel square, overlaps resolved in draw
    order). Moving, thin-lens and 3-D scenes: a high-sample render, interleaved on a 2 x 2
    tile with ``spp`` (default 1024) samples per pixel of a scrambled Sobol' basis, box
    filter, fixed seed (see :attr:`Scene.exact_reference`). ``progress`` as for :func:`render`.

    Examples
    --------
    >>> ref = reference("siemens-star", (16, 16))
    >>> round(float(ref[..., 0].mean()), 6)
    0.5
    """
    s = Scene(scene)
    w, h = parse_size(size)
    if spp is not None:
        spp = checks.integer("samples per pixel", spp, 1, MAX_SPP)
    with usage_errors():
        img, _exact = _native.reference_image(s.native, (w, h), spp, progress=progress)
    return img
