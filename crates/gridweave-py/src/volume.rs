//! Volume rendering: slicing, interleaved slicing and ray marching of a NumPy volume.
use crate::watched::watched;
use crate::{array2, count, to_py};
use gridweave::volume::{
    self, BlockRanges, Compositing, DepthOffsets, Projection, RenderMethod, RenderOptions,
    TransferFunction, Volume, VoxelSlice, Voxels,
};
use numpy::ndarray::ArrayView3;
use numpy::{
    Element, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

fn transfer_function(points: &PyReadonlyArray2<'_, f32>) -> PyResult<TransferFunction> {
    let a = points.as_array();
    if a.shape()[1] != 5 {
        return Err(PyValueError::new_err(format!(
            "a transfer function is an (n, 5) array of (value, r, g, b, alpha), got {} columns",
            a.shape()[1]
        )));
    }
    let pts = a
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4]])
        .collect();
    TransferFunction::new(pts).map_err(to_py)
}

/// A volume owning its voxels in their stored type (uint8, uint16, int16 or float32), with
/// the window of stored values the transfer function's [0, 1] spans and its block ranges.
/// Made once from a (nz, ny, nx) array (copied; float data scanned for finiteness here only);
/// nothing changes it afterwards (`data` is a read-only view of its values).
#[pyclass(module = "gridweave._native", frozen)]
pub(crate) struct StoredVolume {
    vol: Volume,
    ranges: BlockRanges,
}

/// The values of a 3-D array of `T` as an x-fastest vector, and the dims (nx, ny, nz).
fn stored<T: Element + Copy>(a: &Bound<'_, PyArray3<T>>) -> PyResult<(Vec<T>, [usize; 3])> {
    let r = a.try_readonly()?;
    let shape = r.shape().to_vec();
    let v = match r.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => r.as_array().iter().copied().collect(), // C order, whatever the strides
    };
    Ok((v, [shape[2], shape[1], shape[0]]))
}

#[pymethods]
impl StoredVolume {
    #[new]
    fn new(py: Python<'_>, data: &Bound<'_, PyAny>, window: (f64, f64)) -> PyResult<Self> {
        let arr = data.cast::<PyUntypedArray>().map_err(|_| {
            PyValueError::new_err("a volume is a NumPy array of shape (nz, ny, nx)")
        })?;
        if arr.ndim() != 3 {
            return Err(PyValueError::new_err(format!(
                "a volume is a 3-D array (nz, ny, nx), got {} dimensions",
                arr.ndim()
            )));
        }
        let (voxels, dims) = if let Ok(a) = data.cast::<PyArray3<u8>>() {
            let (v, d) = stored(a)?;
            (Voxels::U8(v), d)
        } else if let Ok(a) = data.cast::<PyArray3<u16>>() {
            let (v, d) = stored(a)?;
            (Voxels::U16(v), d)
        } else if let Ok(a) = data.cast::<PyArray3<i16>>() {
            let (v, d) = stored(a)?;
            (Voxels::I16(v), d)
        } else if let Ok(a) = data.cast::<PyArray3<f32>>() {
            let (v, d) = stored(a)?;
            (Voxels::F32(v), d)
        } else {
            return Err(PyValueError::new_err(format!(
                "volume voxels must be uint8, uint16, int16 or float32 (native byte order), got {}",
                arr.dtype()
            )));
        };
        py.detach(|| {
            let vol = Volume::from_voxels(dims, [1.0; 3], voxels, [window.0, window.1])?;
            let ranges = BlockRanges::new(&vol.view());
            Ok(StoredVolume { vol, ranges })
        })
        .map_err(to_py)
    }

    /// The stored values, (nz, ny, nx), read-only, without a copy.
    #[getter]
    fn data<'py>(this: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let [nx, ny, nz] = this.get().vol.dims();
        let owner = this.clone().into_any();
        fn view<'py, T: Element>(
            d: &[T],
            shape: (usize, usize, usize),
            owner: Bound<'py, PyAny>,
        ) -> PyResult<Bound<'py, PyAny>> {
            let a = ArrayView3::from_shape(shape, d)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            // SAFETY: `d` is the frozen StoredVolume's own vector, never reallocated or
            // changed (no method mutates it), and `owner` (that object) becomes the array's
            // base, so the memory outlives the array.
            let arr = unsafe { PyArray3::borrow_from_array(&a, owner) };
            // read-only, for good: the base has no writable buffer, so NumPy refuses to set
            // the flag back
            arr.getattr("flags")?.setattr("writeable", false)?;
            Ok(arr.into_any())
        }
        let shape = (nz, ny, nx);
        match this.get().vol.voxels() {
            VoxelSlice::U8(d) => view(d, shape, owner),
            VoxelSlice::U16(d) => view(d, shape, owner),
            VoxelSlice::I16(d) => view(d, shape, owner),
            VoxelSlice::F32(d) => view(d, shape, owner),
        }
    }

    /// The stored values the transfer function's 0 and 1 stand for.
    #[getter]
    fn window(&self) -> (f64, f64) {
        let [lo, hi] = self.vol.window();
        (lo, hi)
    }

    /// The stored type's NumPy name.
    #[getter]
    fn dtype(&self) -> &'static str {
        self.vol.voxels().type_name()
    }

    /// The (min, max) stored value of each 8³ block (empty-space skipping), (n, 2) float32.
    fn block_ranges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        array2(
            py,
            self.ranges
                .ranges()
                .iter()
                .flat_map(|&(a, b)| [a, b])
                .collect(),
            2,
        )
    }
}

/// Renders a volume on the `backend` (cpu or gpu) with the given voxel spacing; returns
/// (H, W, 4) float32 RGBA.
#[pyfunction]
#[pyo3(signature = (volume, spacing, tf, method="interleaved", planes=60, tile=2, offsets="blue-noise", seed=0,
    size=(512, 512), view=(0.0, -1.0, 0.0), up=None, projection="orthographic", bits8=false,
    early_termination=0.999, ranges=None, progress=None, backend="cpu"))]
#[allow(clippy::too_many_arguments)]
fn render_volume<'py>(
    py: Python<'py>,
    volume: &StoredVolume,
    spacing: (f64, f64, f64),
    tf: PyReadonlyArray2<'py, f32>,
    method: &str,
    planes: i64,
    tile: i64,
    offsets: &str,
    seed: u64,
    size: (i64, i64),
    view: (f64, f64, f64),
    up: Option<(f64, f64, f64)>,
    projection: &str,
    bits8: bool,
    early_termination: f32,
    ranges: Option<PyReadonlyArray2<'py, f32>>,
    progress: Option<Bound<'py, PyAny>>,
    backend: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let tf = transfer_function(&tf)?;
    let vol = volume
        .vol
        .view_with_spacing([spacing.0, spacing.1, spacing.2])
        .map_err(to_py)?;
    // given ranges are checked whatever the backend; the GPU renderers do not use them
    let ranges = match ranges {
        Some(r) => {
            if r.shape()[1] != 2 {
                return Err(PyValueError::new_err("block ranges are an (n, 2) array"));
            }
            let v: Vec<(f32, f32)> = r
                .as_array()
                .rows()
                .into_iter()
                .map(|x| (x[0], x[1]))
                .collect();
            Some(BlockRanges::from_ranges(vol.dims(), v).map_err(to_py)?)
        }
        None => None,
    };
    let o = RenderOptions {
        method: method.parse().map_err(to_py)?,
        planes: count("planes", planes, 1)?,
        tile: count("tile", tile, 1)?,
        offsets: offsets.parse::<DepthOffsets>().map_err(to_py)?,
        seed,
        size: [count("width", size.0, 1)?, count("height", size.1, 1)?],
        view: [view.0, view.1, view.2],
        up: up.map(|u| [u.0, u.1, u.2]),
        projection: projection.parse::<Projection>().map_err(to_py)?,
        compositing: if bits8 {
            Compositing::Bits8
        } else {
            Compositing::Float
        },
        early_termination,
    };
    let (w, h) = (o.size[0], o.size[1]);
    let img = match backend {
        "cpu" => {
            let ranges = ranges.as_ref().unwrap_or(&volume.ranges);
            watched(py, progress.as_ref(), |w| {
                volume::render_with_watched(vol, ranges, &tf, &o, w)
            })?
            .map_err(to_py)?
        }
        #[cfg(feature = "gpu")]
        "gpu" => {
            let ctx = crate::gpu::context().map_err(crate::gpu::gpu_err)?;
            py.detach(|| gridweave_gpu::render_volume(&ctx, vol, &tf, &o))
                .map_err(crate::gpu::gpu_err)?
        }
        #[cfg(not(feature = "gpu"))]
        "gpu" => return Err(crate::gpu::missing()),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown backend '{other}'; use cpu or gpu"
            )))
        }
    };
    img.into_pyarray(py).reshape([h, w, 4])
}

/// A synthetic volume by name (`mlobb`, `phantom`) of side n: float32 values in [0, 1], window
/// (0, 1), made in place (no copy).
#[pyfunction]
fn synthetic_volume(py: Python<'_>, name: &str, n: i64) -> PyResult<StoredVolume> {
    let n = count("n", n, 2)?;
    let v = match name {
        "mlobb" | "marschner-lobb" => py.detach(|| volume::marschner_lobb(n)),
        "phantom" => py.detach(|| volume::phantom(n)),
        _ => {
            return Err(PyValueError::new_err(format!(
                "unknown synthetic volume '{name}'; known: mlobb, phantom"
            )))
        }
    }
    .map_err(to_py)?;
    let ranges = py.detach(|| BlockRanges::new(&v.view()));
    Ok(StoredVolume { vol: v, ranges })
}

/// Control points (n, 5) of a preset transfer function.
#[pyfunction]
fn tf_preset<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let tf = TransferFunction::preset(name).map_err(to_py)?;
    array2(py, tf.points().iter().flatten().copied().collect(), 5)
}

/// Names of the preset transfer functions.
#[pyfunction]
fn tf_presets() -> Vec<&'static str> {
    TransferFunction::PRESETS.to_vec()
}

/// Checks control points and evaluates the transfer function at `values`: (m, 4).
#[pyfunction]
fn tf_eval<'py>(
    py: Python<'py>,
    tf: PyReadonlyArray2<'py, f32>,
    values: Vec<f32>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let tf = transfer_function(&tf)?;
    array2(py, values.iter().flat_map(|&v| tf.eval(v)).collect(), 4)
}

/// Depth offsets of the m × m pixel classes, row-major over the tile.
#[pyfunction]
#[pyo3(signature = (kind, tile, seed=0))]
fn depth_offsets<'py>(
    py: Python<'py>,
    kind: &str,
    tile: i64,
    seed: u64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let kind: DepthOffsets = kind.parse().map_err(to_py)?;
    let v = volume::depth_offsets(kind, count("tile", tile, 1)?, seed).map_err(to_py)?;
    Ok(v.into_pyarray(py))
}

/// Every volume method, in the order the command lists them.
const METHODS: [RenderMethod; 3] = [
    RenderMethod::Slices,
    RenderMethod::Interleaved,
    RenderMethod::RayMarch,
];

/// The canonical name of a volume method (exhaustive, so a new method needs its name here).
fn method_name(m: RenderMethod) -> &'static str {
    match m {
        RenderMethod::Slices => "slices",
        RenderMethod::Interleaved => "interleaved",
        RenderMethod::RayMarch => "raymarch",
    }
}

/// The canonical name of what the core parses `name` as: a volume method (`kind="method"`) or
/// a depth-offset kind (`kind="offsets"`); a name the core refuses raises its error.
#[pyfunction]
fn volume_name(kind: &str, name: &str) -> PyResult<&'static str> {
    match kind {
        "method" => Ok(method_name(name.parse().map_err(to_py)?)),
        "offsets" => {
            let o: DepthOffsets = name.parse().map_err(to_py)?;
            DepthOffsets::NAMES
                .into_iter()
                .find(|n| n.parse::<DepthOffsets>().ok() == Some(o))
                .ok_or_else(|| {
                    PyValueError::new_err(format!("depth offsets '{name}' have no name"))
                })
        }
        _ => Err(PyValueError::new_err(format!(
            "volume_name: kind must be 'method' or 'offsets', got '{kind}'"
        ))),
    }
}

/// Checks a volume's window (low, high) as the volume's constructor does, so that a bad window
/// (an argument) can be told from bad voxels (data); raises the core's error.
#[pyfunction]
fn check_window(low: f64, high: f64) -> PyResult<()> {
    volume::check_window([low, high]).map_err(to_py)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // the core's names and limits, so that Python reads them instead of copying them
    m.add("VOLUME_METHODS", METHODS.map(method_name).to_vec())?;
    m.add("DEPTH_OFFSETS", DepthOffsets::NAMES.to_vec())?;
    m.add("MAX_VOXELS", volume::MAX_VOXELS)?;
    m.add("LUT_SIZE", volume::LUT_SIZE)?;
    m.add("MAX_PLANES", volume::MAX_PLANES)?;
    m.add("MAX_TILE", volume::MAX_TILE)?;
    m.add_function(wrap_pyfunction!(volume_name, m)?)?;
    m.add_function(wrap_pyfunction!(check_window, m)?)?;
    m.add_function(wrap_pyfunction!(render_volume, m)?)?;
    m.add_class::<StoredVolume>()?;
    m.add_function(wrap_pyfunction!(synthetic_volume, m)?)?;
    m.add_function(wrap_pyfunction!(tf_preset, m)?)?;
    m.add_function(wrap_pyfunction!(tf_presets, m)?)?;
    m.add_function(wrap_pyfunction!(tf_eval, m)?)?;
    m.add_function(wrap_pyfunction!(depth_offsets, m)?)?;
    Ok(())
}
