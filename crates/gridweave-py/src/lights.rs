//! Lights: area-light scenes' parameters and instant radiosity renders (watched: Ctrl-C
//! stops them, a callback sees their progress).
use crate::raster::PyScene;
use crate::watched::watched;
use crate::{count, to_py};
use gridweave::lights::{self, RadiosityMethod, RadiosityOptions};
use numpy::{IntoPyArray, PyArray3, PyArrayMethods};
use pyo3::prelude::*;

type LightParams = ([f64; 3], [f64; 3], [f64; 3], [f64; 3]);

/// The scene's area light as (corner, u, v, radiance), or None.
#[pyfunction]
fn area_light(scene: &PyScene) -> Option<LightParams> {
    scene
        .inner
        .area_light
        .as_ref()
        .map(|l| (l.corner, l.u, l.v, l.radiance))
}

/// ∫ cos θ cos θ′ / r² dA of a parallelogram light seen from point p with unit normal n
/// (Lambert's formula; the irradiance divided by the radiance).
#[pyfunction]
fn polygon_irradiance(
    corner: [f64; 3],
    u: [f64; 3],
    v: [f64; 3],
    p: [f64; 3],
    n: [f64; 3],
) -> PyResult<f64> {
    let l = lights::AreaLight {
        corner,
        u,
        v,
        radiance: [1.0; 3],
    };
    l.validate().map_err(to_py)?;
    Ok(lights::polygon_irradiance(&l, p, n))
}

/// The radiosity arguments of the Python API, checked, as the core takes them (the CPU and the
/// GPU entry points share them).
#[allow(clippy::too_many_arguments)]
pub(crate) fn radiosity_options(
    vpls: i64,
    tile: i64,
    method: &str,
    filter: bool,
    size: (i64, i64),
    seed: u64,
    clamp: f64,
    shadow_res: Option<i64>,
) -> PyResult<RadiosityOptions> {
    Ok(RadiosityOptions {
        vpls: count("the number of VPLs", vpls, 1)?,
        tile: count("the tile", tile, 1)?,
        method: method.parse::<RadiosityMethod>().map_err(to_py)?,
        filter,
        size: [count("width", size.0, 1)?, count("height", size.1, 1)?],
        seed,
        clamp,
        shadow_res: shadow_res
            .map(|r| count("the shadow-map side", r, 1))
            .transpose()?,
    })
}

#[pyfunction]
#[pyo3(signature = (scene, vpls, tile, method, filter, size, seed, clamp, shadow_res=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn radiosity_image<'py>(
    py: Python<'py>,
    scene: &PyScene,
    vpls: i64,
    tile: i64,
    method: &str,
    filter: bool,
    size: (i64, i64),
    seed: u64,
    clamp: f64,
    shadow_res: Option<i64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let o = radiosity_options(vpls, tile, method, filter, size, seed, clamp, shadow_res)?;
    let s = scene.inner.clone();
    let img = watched(py, progress.as_ref(), |w| {
        lights::radiosity_watched(&s, &o, w)
    })?
    .map_err(to_py)?;
    img.into_pyarray(py).reshape([o.size[1], o.size[0], 4])
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(area_light, m)?)?;
    m.add_function(wrap_pyfunction!(polygon_irradiance, m)?)?;
    m.add_function(wrap_pyfunction!(radiosity_image, m)?)?;
    m.add("DEFAULT_CLAMP", lights::DEFAULT_CLAMP)?;
    m.add("MAX_VPLS", lights::MAX_VPLS)?;
    Ok(())
}
