"""Area lights: soft shadows and instant radiosity, interleaved.

A lit scene (``soft-shadows``, ``cornell`` or a JSON scene with an ``"area_light"``) is a
static 3-D scene with a parallelogram light; its shaded objects are Lambertian. Soft shadows
render through :func:`gridweave.render` (one shadow map per light sample, the light sample
in pattern dimensions 2 and 3) and :func:`gridweave.reference` (ray-cast visibility,
1024 stratified light samples per pixel). :func:`radiosity` renders instant radiosity with
virtual point lights (VPLs) split over the pixel classes of an ``tile x tile`` tile and
cleaned up by the discontinuity filter. The renderers live in Rust (``gridweave::lights``).
"""

from __future__ import annotations

import os

import numpy as np

from gridweave import _native, checks
from gridweave.errors import FormatError, UsageError
from gridweave.layout import parse_size
from gridweave.render import Progress, Scene

#: The instant-radiosity methods: every pixel all N VPLs, every pixel the same N/tile^2,
#: or pixel class c the c-th of tile^2 subsets of the N VPLs.
RADIOSITY_METHODS: tuple[str, ...] = ("all", "accumulation", "interleaved")
#: Filters after the VPL sum: the geometry-aware tile x tile average, or none.
RADIOSITY_FILTERS: tuple[str, ...] = ("discontinuity", "none")
#: Largest number of VPLs.
MAX_VPLS: int = int(_native.MAX_VPLS)
#: Default floor of the geometry term's distance, as a fraction of the scene's diagonal.
DEFAULT_CLAMP: float = float(_native.DEFAULT_CLAMP)


def area_light(scene: Scene | str | os.PathLike[str]) -> dict[str, list[float]] | None:
    """The scene's area light (``corner``, ``u``, ``v``, ``radiance``), or ``None``.

    Examples
    --------
    >>> area_light("cornell")["u"]
    [0.5, 0.0, 0.0]
    >>> area_light("siemens-star") is None
    True
    """
    p = _native.area_light(Scene(scene).native)
    if p is None:
        return None
    return {k: [float(x) for x in v] for k, v in zip(("corner", "u", "v", "radiance"), p, strict=True)}


def lambert_irradiance(corner: tuple[float, float, float], u: tuple[float, float, float],
                       v: tuple[float, float, float], point: tuple[float, float, float],
                       normal: tuple[float, float, float]) -> float:
    """Irradiance over radiance, the integral of cos(t) cos(t') / r^2 over a parallelogram light,
    at a point with a unit normal, by Lambert's polygon formula (no occlusion).

    Examples
    --------
    >>> e = lambert_irradiance((-50, 1, -50), (100, 0, 0), (0, 0, 100), (0, 0, 0), (0, 1, 0))
    >>> round(e / np.pi, 4)  # a huge light just above: nearly the whole hemisphere, E = pi L
    0.9997
    """
    try:
        return float(_native.polygon_irradiance(tuple(map(float, corner)), tuple(map(float, u)),
                                                tuple(map(float, v)), tuple(map(float, point)),
                                                tuple(map(float, normal))))
    except ValueError as e:
        raise UsageError(str(e)) from None


def radiosity(
    scene: Scene | str | os.PathLike[str],
    vpls: int = 256,
    tile: int = 4,
    method: str = "interleaved",
    filter: str = "discontinuity",  # noqa: A002 - the command's name
    size: tuple[int, int] | str = (512, 512),
    seed: int = 0,
    clamp: float = DEFAULT_CLAMP,
    backend: str = "cpu",
    progress: Progress | None = None,
) -> np.ndarray:
    """Instant radiosity of a lit scene: ``(H, W, 4)`` float32 linear RGBA.

    ``vpls`` virtual point lights from quasi-random (Halton) light paths, each with a
    hemicube shadow map. ``all`` shades every pixel with all of them (the cost reference),
    ``accumulation`` every pixel with the same ``vpls // tile**2``, ``interleaved`` pixel
    class (i mod tile, j mod tile) with its own subset of ``vpls / tile**2``; ``filter=
    "discontinuity"`` then averages irradiance over the ``tile x tile`` neighbourhood where
    depth and normal agree. ``clamp`` floors the distance in the geometry term at that
    fraction of the scene's diagonal (0: unclamped; the clamp removes the bright spots near
    VPLs at the cost of some missing light in corners). ``backend="gpu"`` renders the VPLs'
    shadow maps and sums their light through wgpu (:mod:`gridweave.gpu`), the same VPLs, pixel
    classes, clamp and filter. ``progress(done, total)``, if given, is called about every 50 ms
    with the VPLs done (CPU backend); Ctrl-C stops the CPU render promptly
    (``KeyboardInterrupt``).

    Examples
    --------
    >>> img = radiosity("cornell", vpls=32, tile=2, size=(24, 24))
    >>> img.shape, bool(img[..., :3].mean() > 0)
    ((24, 24, 4), True)
    """
    s = Scene(scene)
    if method not in RADIOSITY_METHODS:
        raise UsageError(f"unknown radiosity method {method!r}; known: {', '.join(RADIOSITY_METHODS)}")
    if filter not in RADIOSITY_FILTERS:
        raise UsageError(f"unknown filter {filter!r}; known: {', '.join(RADIOSITY_FILTERS)}")
    for name, v, hi in (("vpls", vpls, MAX_VPLS), ("tile", tile, 64)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= hi:
            raise UsageError(f"{name} must be an integer between 1 and {hi}, got {v!r}")
    seed = checks.seed(seed)
    c = checks.real("clamp", clamp)
    if not 0 <= c < 1:
        raise UsageError(f"clamp must be in [0, 1) (a fraction of the scene's diagonal), got {clamp!r}")
    w, h = parse_size(size)
    from gridweave import gpu

    if gpu.check_backend(backend) == "gpu":
        return gpu._call(_native.gpu_radiosity, s.native, int(vpls), int(tile), method, filter == "discontinuity",
                         (w, h), int(seed), c)
    try:
        return _native.radiosity_image(s.native, int(vpls), int(tile), method, filter == "discontinuity",
                                       (w, h), int(seed), c, progress=progress)
    except FormatError:
        raise
    except ValueError as e:
        raise UsageError(str(e)) from None
