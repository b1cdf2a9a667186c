// Volume rendering on the GPU, after the CPU definitions of gridweave::volume:
// voxel-index coordinates, the same trilinear interpolation (f32, clamped to the box of the
// voxel centres), the same premultiplied lookup table of LUT_SIZE entries, emission-absorption
// compositing. Each grid (pixel class of the m x m tile) has its own depth offset.

struct Params {
    // nx, ny, nz (as f32), planes
    dims: vec4<f32>,
    // ray direction in index units per unit of depth (xyz)
    dir: vec4<f32>,
    near: f32,
    delta: f32,
    planes: u32,
    bits8: u32,
    stop: f32,
    lut_max: f32,
    // the window's low end and lut_max / (high - low)
    low: f32,
    scale: f32,
}

// Per grid: index-space ray origin of sample (0, 0) (xyz) and its depth offset (w), the
// origin's change per low-resolution column (da) and row (db), and the low-res size.
struct GridRay {
    origin: vec4<f32>,
    da: vec4<f32>,
    db: vec4<f32>,
    size: vec4<u32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var vol: texture_3d<f32>;
@group(0) @binding(2) var<storage, read> lut: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> grids: array<GridRay>;

fn voxel(i: vec3<i32>) -> f32 {
    // the stored value (the texel type is the volume's: f32, u32 or i32)
    return f32(textureLoad(vol, i, 0).r);
}

fn trilinear(u: vec3<f32>) -> f32 {
    let hi = params.dims.xyz - vec3<f32>(1.0);
    let f = clamp(u, vec3<f32>(0.0), hi);
    let n = vec3<i32>(params.dims.xyz);
    let i = min(vec3<i32>(f), n - vec3<i32>(2));
    let t = f - vec3<f32>(i);
    let c000 = voxel(i);
    let c100 = voxel(i + vec3<i32>(1, 0, 0));
    let c010 = voxel(i + vec3<i32>(0, 1, 0));
    let c110 = voxel(i + vec3<i32>(1, 1, 0));
    let c001 = voxel(i + vec3<i32>(0, 0, 1));
    let c101 = voxel(i + vec3<i32>(1, 0, 1));
    let c011 = voxel(i + vec3<i32>(0, 1, 1));
    let c111 = voxel(i + vec3<i32>(1, 1, 1));
    let c00 = c000 + t.x * (c100 - c000);
    let c10 = c010 + t.x * (c110 - c010);
    let c01 = c001 + t.x * (c101 - c001);
    let c11 = c011 + t.x * (c111 - c011);
    let c0 = c00 + t.y * (c10 - c00);
    let c1 = c01 + t.y * (c11 - c01);
    return c0 + t.z * (c1 - c0);
}

fn classify(v: f32) -> vec4<f32> {
    let k = u32(clamp((v - params.low) * params.scale + 0.5, 0.0, params.lut_max));
    return lut[k];
}

// The ray through low-res sample (a, b) of grid g clipped to the box: (origin, z0, z1);
// z0 > z1 when it misses.
struct Clipped {
    origin: vec3<f32>,
    z0: f32,
    z1: f32,
}

fn clip(g: GridRay, a: f32, b: f32) -> Clipped {
    let o = g.origin.xyz + a * g.da.xyz + b * g.db.xyz;
    let d = params.dir.xyz;
    var z0 = -3.0e38;
    var z1 = 3.0e38;
    for (var ax = 0; ax < 3; ax = ax + 1) {
        let hi = params.dims[ax] - 1.0;
        if (abs(d[ax]) < 1.0e-30) {
            if (o[ax] < 0.0 || o[ax] > hi) {
                z0 = 1.0;
                z1 = 0.0;
            }
        } else {
            let t0 = (0.0 - o[ax]) / d[ax];
            let t1 = (hi - o[ax]) / d[ax];
            z0 = max(z0, min(t0, t1));
            z1 = min(z1, max(t0, t1));
        }
    }
    return Clipped(o, z0, z1);
}

fn q8(v: vec4<f32>) -> vec4<f32> {
    return floor(v * 255.0 + vec4<f32>(0.5)) * (1.0 / 255.0);
}

// ---- slicing: one full-viewport polygon per plane, back to front, blended by the ROP ----

struct SliceOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) layer: u32,
    @location(1) @interpolate(flat) plane: u32,
}

@vertex
fn slice_vs(@builtin(vertex_index) vi: u32, @builtin(instance_index) inst: u32) -> SliceOut {
    // instance = layer * planes + i; plane k = planes - 1 - i (farthest first)
    let corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    var out: SliceOut;
    out.pos = vec4<f32>(corners[vi], 0.5, 1.0);
    out.layer = inst / params.planes;
    out.plane = params.planes - 1u - inst % params.planes;
    return out;
}

@fragment
fn slice_fs(in: SliceOut) -> @location(0) vec4<f32> {
    let g = grids[in.layer];
    let a = floor(in.pos.x);
    let b = floor(in.pos.y);
    let r = clip(g, a, b);
    // plane k at depth near + (k + offset) * delta, inside the clipped ray
    let z = params.near + (f32(in.plane) + g.origin.w) * params.delta;
    if (r.z0 > r.z1 || z < r.z0 || z > r.z1) {
        discard;
    }
    return classify(trilinear(r.origin + z * params.dir.xyz));
}

// ---- ray marching: one invocation per low-res sample, front to back, early termination ----

@group(0) @binding(4) var out_layers: texture_storage_2d_array<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn march(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = grids[id.z];
    if (id.x >= g.size.x || id.y >= g.size.y) {
        return;
    }
    let r = clip(g, f32(id.x), f32(id.y));
    var acc = vec4<f32>(0.0);
    // samples delta apart along the ray from its entry, shifted by the grid's offset
    let n = floor((r.z1 - r.z0) / params.delta - g.origin.w);
    if (r.z0 <= r.z1 && n >= 0.0) {
        let z0 = r.z0 + g.origin.w * params.delta;
        for (var k = 0u; k <= u32(n); k = k + 1u) {
            let z = z0 + f32(k) * params.delta;
            let s = classify(trilinear(r.origin + z * params.dir.xyz));
            acc = acc + (1.0 - acc.w) * s;
            if (params.bits8 != 0u) {
                acc = q8(acc);
            }
            if (acc.w >= params.stop) {
                break;
            }
        }
    }
    textureStore(out_layers, vec2<u32>(id.x, id.y), id.z, acc);
}
