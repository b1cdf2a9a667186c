//! Bindings of the GPU backend (`gridweave-gpu`): adapters, the interleave pass, triangle
//! and volume renders. Backend failures (no adapter, device lost) raise `RuntimeError`
//! with the message; bad arguments raise `ValueError`. `gridweave.gpu` wraps these.
use crate::layout::PyLayout;
use crate::to_py;
use gridweave::volume::{Camera, ClassLayout, Projection, VolumeView};
use gridweave::{Error, Filter, Grid, Layout};
use gridweave_gpu::volume::{GpuVolume, VolumeMethod, VolumeRenderer};
use gridweave_gpu::{GpuContext, ScreenTriangle, TriangleRenderer, TriangleScene};
use numpy::{
    IntoPyArray, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex};

/// The GPU context, opened once per value of `GRIDWEAVE_GPU_BACKENDS` and kept (opening an
/// adapter and device takes a good fraction of a second on a software adapter). The scene and
/// volume bindings' `backend="gpu"` calls `gridweave_gpu::render_scene` /
/// `gridweave_gpu::render_volume` with it and the CPU renderers' options, mapping errors with
/// [`gpu_err`].
pub(crate) fn context() -> gridweave::Result<Arc<GpuContext>> {
    static CTX: Mutex<Option<(String, Arc<GpuContext>)>> = Mutex::new(None);
    let key = std::env::var(gridweave_gpu::BACKENDS_ENV).unwrap_or_default();
    let mut held = CTX.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((k, c)) = held.as_ref() {
        if *k == key {
            return Ok(c.clone());
        }
    }
    *held = None;
    let c = Arc::new(GpuContext::new()?);
    *held = Some((key, c.clone()));
    Ok(c)
}

/// Backend errors as RuntimeError, the rest as ValueError.
pub(crate) fn gpu_err(e: Error) -> PyErr {
    match e {
        Error::Backend(m) => PyRuntimeError::new_err(m),
        other => to_py(other),
    }
}

fn image<'py>(
    py: Python<'py>,
    v: Vec<f32>,
    size: [usize; 2],
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    v.into_pyarray(py).reshape([size[1], size[0], 4])
}

/// The adapters found: a list of dicts (name, backend, device_type, driver).
#[pyfunction]
fn gpu_adapters(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    let found = py.detach(gridweave_gpu::adapters).map_err(gpu_err)?;
    found
        .into_iter()
        .map(|a| {
            let d = PyDict::new(py);
            d.set_item("name", a.name)?;
            d.set_item("backend", a.backend)?;
            d.set_item("device_type", a.device_type)?;
            d.set_item("driver", a.driver)?;
            Ok(d)
        })
        .collect()
}

/// The adapter a GPU render would use (a dict as in `gpu_adapters`); RuntimeError if none.
#[pyfunction]
fn gpu_adapter(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let ctx = py.detach(context).map_err(gpu_err)?;
    let a = ctx.adapter();
    let d = PyDict::new(py);
    d.set_item("name", &a.name)?;
    d.set_item("backend", &a.backend)?;
    d.set_item("device_type", &a.device_type)?;
    d.set_item("driver", &a.driver)?;
    Ok(d)
}

fn filter(name: &str) -> PyResult<Filter> {
    name.parse().map_err(to_py)
}

fn tiled(layout: &Layout) -> PyResult<()> {
    if layout.is_per_pixel() {
        return Err(PyValueError::new_err(
            "the independent method has no regular grids; the GPU backend renders tiled layouts only (use backend='cpu')",
        ));
    }
    Ok(())
}

/// Interleaves grid images (one (h, w, 4) float32 array per grid, in grid order) on the GPU.
#[pyfunction]
#[pyo3(signature = (layout, images, filter_name = "box"))]
fn gpu_interleave<'py>(
    py: Python<'py>,
    layout: &PyLayout,
    images: Vec<PyReadonlyArray3<'py, f32>>,
    filter_name: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let l = &layout.inner;
    tiled(l)?;
    let f = filter(filter_name)?;
    if images.len() != l.grids().len() {
        return Err(PyValueError::new_err(format!(
            "{} images for a layout of {} grids",
            images.len(),
            l.grids().len()
        )));
    }
    let mut data = Vec::with_capacity(images.len());
    for (g, img) in l.grids().iter().zip(&images) {
        let a = img.as_array();
        if a.shape() != [g.size[1], g.size[0], 4] {
            return Err(PyValueError::new_err(format!(
                "grid {} image has shape {:?}, expected ({}, {}, 4)",
                g.index,
                a.shape(),
                g.size[1],
                g.size[0]
            )));
        }
        data.push(a.iter().copied().collect::<Vec<f32>>());
    }
    let size = l.size();
    let out = py
        .detach(|| {
            let ctx = context()?;
            let pairs: Vec<(&Grid, &[f32])> = l
                .grids()
                .iter()
                .zip(&data)
                .map(|(g, d)| (g, d.as_slice()))
                .collect();
            gridweave_gpu::interleave(&ctx, size, f, &pairs)
        })
        .map_err(gpu_err)?;
    image(py, out, size)
}

/// A static list of screen triangles (no motion, no lens) as a GPU scene.
struct StaticTriangles {
    tris: Vec<ScreenTriangle>,
    background: [f32; 4],
    depth: bool,
}

impl TriangleScene for StaticTriangles {
    fn screen_triangles(
        &self,
        _size: [usize; 2],
        _time: f64,
        _lens: [f64; 2],
    ) -> Vec<ScreenTriangle> {
        self.tris.clone()
    }
    fn background(&self) -> [f32; 4] {
        self.background
    }
    fn depth_test(&self) -> bool {
        self.depth
    }
    fn is_static(&self) -> bool {
        true
    }
}

/// Renders screen triangles ((n, 3, 3) float32: x, y pixels, z depth) with colours ((n, 4)
/// float32, linear) over a tiled layout on the GPU: every grid into a texture-array layer,
/// interleaved by the compute pass. Returns (H, W, 4) float32.
#[pyfunction]
#[pyo3(signature = (layout, triangles, colors, background, depth_test = true, filter_name = "box"))]
fn gpu_render_triangles<'py>(
    py: Python<'py>,
    layout: &PyLayout,
    triangles: PyReadonlyArray3<'py, f32>,
    colors: PyReadonlyArray2<'py, f32>,
    background: [f32; 4],
    depth_test: bool,
    filter_name: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let l = &layout.inner;
    tiled(l)?;
    let f = filter(filter_name)?;
    let t = triangles.as_array();
    let c = colors.as_array();
    if t.shape()[1..] != [3, 3] || c.shape() != [t.shape()[0], 4] {
        return Err(PyValueError::new_err(format!(
            "triangles must be (n, 3, 3) and colors (n, 4); got {:?} and {:?}",
            t.shape(),
            c.shape()
        )));
    }
    if t.iter().chain(c.iter()).any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(
            "triangles and colors must be finite (no NaN or infinity)",
        ));
    }
    let tris = (0..t.shape()[0])
        .map(|k| ScreenTriangle {
            p: [0, 1, 2].map(|v| [t[[k, v, 0]], t[[k, v, 1]], t[[k, v, 2]]]),
            color: [c[[k, 0]], c[[k, 1]], c[[k, 2]], c[[k, 3]]],
        })
        .collect();
    let scene = StaticTriangles {
        tris,
        background,
        depth: depth_test,
    };
    let size = l.size();
    let out = py
        .detach(|| {
            let ctx = context()?;
            TriangleRenderer::new(&ctx, &scene, size)?.render_layout(l, f)
        })
        .map_err(gpu_err)?;
    image(py, out, size)
}

/// Renders a volume ((nz, ny, nx) float32, values in [0, 1]) on the GPU with a premultiplied
/// lookup table ((L, 4) float32), an orthographic camera along −view, `planes` planes, the
/// m × m class layout whose depth offsets are `offsets` (m² values in [0, 1), row-major over
/// the tile), by `method` "slices" or "raymarch". Returns (H, W, 4) float32 premultiplied.
#[pyfunction]
#[pyo3(signature = (volume, spacing, lut, view, up, size, method, planes, offsets, bits8 = false, early_termination = 0.999))]
#[allow(clippy::too_many_arguments)]
fn gpu_render_volume<'py>(
    py: Python<'py>,
    volume: PyReadonlyArray3<'py, f32>,
    spacing: [f64; 3],
    lut: PyReadonlyArray2<'py, f32>,
    view: [f64; 3],
    up: Option<[f64; 3]>,
    size: (i64, i64),
    method: &str,
    planes: i64,
    offsets: PyReadonlyArray1<'py, f64>,
    bits8: bool,
    early_termination: f32,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let v = volume.as_array();
    let dims = [v.shape()[2], v.shape()[1], v.shape()[0]];
    let data: Vec<f32> = v.iter().copied().collect();
    let la = lut.as_array();
    if la.ndim() != 2 || la.shape()[1] != 4 {
        return Err(PyValueError::new_err(format!(
            "the lookup table must be (L, 4), got {:?}",
            la.shape()
        )));
    }
    let lut: Vec<[f32; 4]> = la
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3]])
        .collect();
    let method = match method.trim().to_ascii_lowercase().as_str() {
        "slices" | "slicing" | "interleaved" => VolumeMethod::Slices,
        "raymarch" | "ray-march" | "raymarching" => VolumeMethod::RayMarch,
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown GPU volume method '{other}'; use slices or raymarch"
            )))
        }
    };
    let planes = crate::count("planes", planes, 1)?;
    let size = [
        crate::count("width", size.0, 1)?,
        crate::count("height", size.1, 1)?,
    ];
    let offs: Vec<f64> = offsets.as_array().iter().copied().collect();
    let m = (0..=gridweave::volume::MAX_TILE)
        .find(|m| m * m == offs.len())
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "{} depth offsets: need m² for an m × m tile (m at most {})",
                offs.len(),
                gridweave::volume::MAX_TILE
            ))
        })?;
    let out = py
        .detach(|| {
            let classes = ClassLayout::new(m, offs, size)?;
            let ctx = context()?;
            let view_ = VolumeView::new(dims, spacing, &data)?;
            let vol = GpuVolume::new(&ctx, view_)?;
            let cam = Camera::new(view, up, Projection::Orthographic, size, view_.radius())?;
            VolumeRenderer::new(&vol, &lut, cam, method, planes, bits8, early_termination)?
                .render_classes(&classes)
        })
        .map_err(gpu_err)?;
    image(py, out, size)
}

/// Instant radiosity of a lit scene on the GPU: the arguments of `radiosity_image`.
#[pyfunction]
#[pyo3(signature = (scene, vpls, tile, method, filter, size, seed, clamp, shadow_res=None))]
#[allow(clippy::too_many_arguments)]
fn gpu_radiosity<'py>(
    py: Python<'py>,
    scene: &crate::raster::PyScene,
    vpls: i64,
    tile: i64,
    method: &str,
    filter: bool,
    size: (i64, i64),
    seed: u64,
    clamp: f64,
    shadow_res: Option<i64>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let o = crate::lights::radiosity_options(
        vpls, tile, method, filter, size, seed, clamp, shadow_res,
    )?;
    let ctx = context().map_err(gpu_err)?;
    let s = scene.inner.clone();
    let img = py
        .detach(|| gridweave_gpu::radiosity::radiosity(&ctx, &s, &o))
        .map_err(gpu_err)?;
    image(py, img, o.size)
}

/// Registers the GPU functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(gpu_radiosity, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_adapters, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_adapter, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_interleave, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_render_triangles, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_render_volume, m)?)?;
    Ok(())
}
