"""``gridweave bench raster``: the rasterizer's methods side by side in one run, and Mesa's
llvmpipe OpenGL rasterizer (moderngl, EGL) drawing the same scene as a 16-pass jittered
accumulation buffer.

Scenes: ``star-triangles`` (the siemens star plus 2000 small seeded triangles) and
``siemens-star``, 1024 x 1024, 16 spp, box filter. Rows, per scene: accumulation, interleaved
(2 x 2), independent and llvmpipe, each with its cost per sample; for ``star-triangles`` also
the grid-image path's two parts (every grid rendered to an image, then the interleaving pass),
which the fused renderer replaces. Then the targets (interleaved against llvmpipe and against
the own accumulation buffer), the floor this machine allows (writing the final image once at
the measured memory write bandwidth) and the peak memory of a 1024 x 1024, 64 spp interleaved
render against the final image. Rounds alternate the cases (accumulation and interleaved, whose
ratio is a target, three more times per round); each case's best round counts. The
SIMD path the kernels ran with is in the machine record (``simd_path``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from gridweave import _native, patterns
from gridweave.bench import best_times
from gridweave.render import Scene, render

SCENE = "star-triangles"
# extra alternating rounds of accumulation and interleaved per round
PAIR_ROUNDS = 3


_VS = """
#version 330
in vec2 pos;
in vec4 col;
uniform vec2 size;
uniform vec2 shift;
out vec4 v_col;
void main() {
    vec2 p = pos + shift;
    gl_Position = vec4(2.0 * p.x / size.x - 1.0, 1.0 - 2.0 * p.y / size.y, 0.0, 1.0);
    v_col = col;
}
"""
_FS = """
#version 330
in vec4 v_col;
out vec4 color;
void main() { color = v_col; }
"""
_QUAD_VS = """
#version 330
in vec2 pos;
out vec2 uv;
void main() { uv = 0.5 * (pos + 1.0); gl_Position = vec4(pos, 0.0, 1.0); }
"""
_QUAD_FS = """
#version 330
uniform sampler2D pass_image;
uniform float weight;
in vec2 uv;
out vec4 color;
void main() { color = weight * texture(pass_image, uv); }
"""


def llvmpipe_accumulation(scene: Scene, size: tuple[int, int], jitter: np.ndarray,
                          repeat: int) -> tuple[float, np.ndarray, str]:
    """Draw the scene's screen triangles with OpenGL (EGL, headless) once per jitter offset
    and add the passes in a float accumulation buffer (weight 1/n, additive blending), as
    Haeberli and Akeley's accumulation buffer does; read the image back. Returns the best
    time, the (H, W, 4) image (y down) and the renderer string. Raises if EGL is missing."""
    import moderngl

    w, h = size
    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        renderer = ctx.info.get("GL_RENDERER", "?")
        p, c = scene.screen_triangles(size)
        data = np.concatenate([p[:, :, :2], np.repeat(c[:, None, :], 3, axis=1)], axis=2)
        vbo = ctx.buffer(np.ascontiguousarray(data, dtype="f4").tobytes())
        prog = ctx.program(vertex_shader=_VS, fragment_shader=_FS)
        vao = ctx.vertex_array(prog, [(vbo, "2f 4f", "pos", "col")])
        prog["size"].value = (float(w), float(h))
        quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
        qprog = ctx.program(vertex_shader=_QUAD_VS, fragment_shader=_QUAD_FS)
        qvao = ctx.vertex_array(qprog, [(quad, "2f", "pos")])
        pass_tex = ctx.texture((w, h), 4, dtype="f1")
        pass_fbo = ctx.framebuffer(color_attachments=[pass_tex])
        acc_tex = ctx.texture((w, h), 4, dtype="f4")
        acc_fbo = ctx.framebuffer(color_attachments=[acc_tex])
        qprog["weight"].value = 1.0 / len(jitter)
        bg = tuple(float(v) for v in scene.native.background)

        def frame() -> np.ndarray:
            acc_fbo.use()
            acc_fbo.clear(0.0, 0.0, 0.0, 0.0)
            for ox, oy in jitter:
                pass_fbo.use()
                ctx.disable(moderngl.BLEND)
                pass_fbo.clear(*bg)
                # GL samples pixel centres: move the geometry so (i + ox, j + oy) is sampled
                prog["shift"].value = (0.5 - float(ox), 0.5 - float(oy))
                vao.render(moderngl.TRIANGLES)
                acc_fbo.use()
                ctx.enable(moderngl.BLEND)
                ctx.blend_func = moderngl.ONE, moderngl.ONE
                pass_tex.use(0)
                qvao.render(moderngl.TRIANGLE_STRIP)
            raw = acc_fbo.read(components=4, dtype="f4")
            return np.frombuffer(raw, dtype=np.float32).reshape(h, w, 4)[::-1]

        frame()  # compile and warm up
        t, img = best_times({"frame": frame}, repeat)["frame"]
        return t, img, renderer
    finally:
        ctx.release()


def _load() -> float:
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return float("nan")


_RSS_CHILD = r"""
import sys
from gridweave.render import Scene, render

def hwm():  # peak RSS of this process image (VmHWM)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    raise OSError("no VmHWM in /proc/self/status")

n = int(sys.argv[1])
scene = Scene("siemens-star")
render(scene, "interleaved", spp=4, tile=2, size=(16, 16))  # load everything first
base = hwm()
img = render(scene, "interleaved", spp=64, tile=2, size=(n, n))
print(base, hwm(), img.nbytes)
"""


def memory_bench(quick: bool) -> dict[str, Any]:
    """Peak RSS of a fresh process rendering siemens-star interleaved at 64 spp (1024 x 1024;
    256 x 256 when quick), above its RSS before the render, against the final image's bytes."""
    n = 256 if quick else 1024
    r = subprocess.run([sys.executable, "-c", _RSS_CHILD, str(n)], capture_output=True, text=True,
                       check=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    base, peak, image = (int(v) for v in r.stdout.split())
    return {"size": [n, n], "spp": 64, "baseline_MiB": base / 2**20, "peak_MiB": peak / 2**20,
            "image_MiB": image / 2**20, "peak_above_baseline_over_image": (peak - base) / image}


def write_bandwidth(nbytes: int = 256 << 20, repeat: int = 3) -> float:
    """Memory write bandwidth of one core in bytes per second: the best time to fill an
    ``nbytes`` float32 array that is already mapped.

    Examples
    --------
    >>> write_bandwidth(1 << 20, repeat=1) > 0
    True
    """
    a = np.zeros(nbytes // 4, dtype=np.float32)
    t = best_times({"fill": lambda: a.fill(1.0)}, repeat)["fill"].seconds
    return nbytes / t


def _scene_bench(name: str, size: tuple[int, int], spp: int, repeat: int,
                 parts: bool) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    scene = Scene(name)
    cases: dict[str, Callable[[], Any]] = {
        "accumulation": lambda: render(scene, "accumulation", spp=spp, size=size),
        "interleaved": lambda: render(scene, "interleaved", spp=spp, tile=2, size=size),
        "independent": lambda: render(scene, "independent", spp=spp, size=size),
    }
    if parts:
        cases["parts"] = lambda: _native.time_render_parts(scene.native, "interleaved", "blue-noise", spp, 2.0,
                                                           size, 0)
    best = dict.fromkeys(cases, float("inf"))
    grids_best, pass_best = float("inf"), float("inf")
    img_acc = None
    # the two coherent methods take tens of milliseconds and their ratio is a target: each
    # round times them PAIR_ROUNDS more times, alternating, so that a burst of load on a shared
    # machine does not decide it
    pair = {k: cases[k] for k in ("accumulation", "interleaved")}
    for _ in range(repeat):  # one round at a time: each round's split of "parts" counts
        for case, (t, res) in best_times(cases, 1).items():
            best[case] = min(best[case], t)
            if case == "accumulation":
                img_acc = res
            if case == "parts":
                grids_best, pass_best = min(grids_best, res[0]), min(pass_best, res[1])
        for case, (t, _res) in best_times(pair, PAIR_ROUNDS).items():
            best[case] = min(best[case], t)
    assert img_acc is not None
    samples = size[0] * size[1] * spp
    t_acc, t_int, t_ind = best["accumulation"], best["interleaved"], best["independent"]

    def row(what: str, t: float) -> dict[str, Any]:
        return {"what": what, "scene": name, "seconds": t, "over_interleaved": t / t_int,
                "ns_per_sample": t / samples * 1e9}

    rows = [row("accumulation (16 grids)", t_acc), row("interleaved 2x2 (64 grids)", t_int),
            row("independent (per sample)", t_ind)]
    if parts:
        rows += [row("grid-image path: grids alone (scan conversion)", grids_best),
                 row("grid-image path: interleaving pass alone", pass_best)]
    summary: dict[str, Any] = {"interleaved_over_accumulation": t_int / t_acc,
                               "independent_over_interleaved": t_ind / t_int,
                               "interleaved_ns_per_sample": t_int / samples * 1e9}
    if parts:
        summary["grid_image_path_over_interleaved"] = (grids_best + pass_best) / t_int
    jitter = patterns.generate("blue-noise", spp, seed=0)  # the accumulation render's pattern
    try:
        t_gl, img_gl, renderer = llvmpipe_accumulation(scene, size, jitter, repeat)
    except Exception as e:  # noqa: BLE001 - any EGL/driver failure skips only this row
        summary["llvmpipe"] = f"skipped: OpenGL through EGL is not available ({type(e).__name__}: {e})"
        rows.append({"what": "llvmpipe 16-pass accumulation", "scene": name, "seconds": float("nan"),
                     "over_interleaved": float("nan"), "note": "skipped: EGL unavailable"})
    else:
        diff = float(np.sqrt(np.mean((img_gl[..., :3] - img_acc[..., :3]) ** 2)))
        rows.append({**row(f"llvmpipe 16-pass accumulation ({renderer})", t_gl)})
        summary["llvmpipe_over_interleaved"] = t_gl / t_int
        summary["interleaved_over_llvmpipe"] = t_int / t_gl
        summary["llvmpipe_rmse_vs_gridweave_accumulation"] = diff
    return rows, summary


# the targets of the fused renderer: (summary key, bound)
TARGETS = (("interleaved_over_llvmpipe", 0.33), ("interleaved_over_accumulation", 1.05))


def raster_bench(quick: bool = False) -> dict[str, Any]:
    """The rasterizer benchmark (see the module docstring)."""
    size = (256, 256) if quick else (1024, 1024)
    spp, repeat = 16, 1 if quick else 5
    rows: list[dict[str, Any]] = []
    scenes: dict[str, Any] = {}
    for name in (SCENE, "siemens-star"):
        r, summary = _scene_bench(name, size, spp, repeat, parts=name == SCENE)
        rows += r
        scenes[name] = summary
    for name, summary in scenes.items():
        for key, bound in TARGETS:
            if key in summary:
                rows.append({"what": f"target {key} <= {bound}", "scene": name, "seconds": float("nan"),
                             "ratio": summary[key], "met": bool(summary[key] <= bound)})
    bandwidth = write_bandwidth(64 << 20 if quick else 256 << 20)
    image_bytes = size[0] * size[1] * 16
    floor = image_bytes / bandwidth
    rows.append({"what": "floor: write the final image once (one core's write bandwidth)", "scene": SCENE,
                 "seconds": float("nan"), "floor_s": floor, "write_GBps": bandwidth / 1e9,
                 "interleaved_over_floor": scenes[SCENE]["interleaved_ns_per_sample"] * 1e-9 * size[0] * size[1]
                 * spp / floor})
    mem = memory_bench(quick)
    rows.append({"what": f"peak RSS, {mem['size'][0]}x{mem['size'][1]} {mem['spp']} spp interleaved",
                 "scene": "siemens-star", "seconds": float("nan"),
                 "peak_above_baseline_MiB": mem["peak_MiB"] - mem["baseline_MiB"], "image_MiB": mem["image_MiB"],
                 "over_image": mem["peak_above_baseline_over_image"],
                 "met": bool(mem["peak_above_baseline_over_image"] < 3.0)})
    main = scenes[SCENE]
    result: dict[str, Any] = {
        "scene": SCENE, "size": list(size), "spp": spp, "simd_path": _native.build_info().get("simd"),
        **{k: v for k, v in main.items()},
        "scenes": scenes, "floor_seconds": floor, "write_bandwidth_GBps": bandwidth / 1e9, "memory": mem,
        "load_average_1min": _load(),
    }
    result["triangles"] = Scene(SCENE).triangle_count
    result["rows"] = rows
    return result
