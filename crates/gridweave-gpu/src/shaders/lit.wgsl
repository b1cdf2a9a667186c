// Soft shadows: one grid of a lit scene (grid_view.wgsl comes first). Each fragment stands
// for one grid sample: the camera ray through the sample's screen position meets the plane
// of the world triangle the rasterizer found there; a shaded (Lambertian) triangle is lit
// by the grid's light sample point when the hemicube shadow map of that point (5 layers of
// the depth array) sees it, with the CPU shadow map's slope-scaled bias.

struct LitGrid {
    view: GridView,
    // xyz: the grid's light sample point
    light: vec4<f32>,
    // x: the first of the grid's 5 shadow-map layers
    layer: vec4<u32>,
}

struct Face {
    r: vec4<f32>,
    d: vec4<f32>,
    f: vec4<f32>,
}

struct LitParams {
    // the ray through screen position (x, y) leaves eye along d0 + x dx + y dy
    eye: vec4<f32>,
    d0: vec4<f32>,
    dx: vec4<f32>,
    dy: vec4<f32>,
    // xyz: the light's unit normal; w: its area / pi
    light_n: vec4<f32>,
    radiance: vec4<f32>,
    // bias in texels, largest slope factor, near distance, face side in texels
    shadow: vec4<f32>,
    // the hemicube: the face along the light normal, then four side faces (upper halves)
    faces: array<Face, 5>,
}

struct Tri {
    // xyz: first corner; w: 1 for shaded (Lambertian) triangles
    v0: vec4<f32>,
    // unit geometric normal
    n: vec4<f32>,
    // albedo (shaded) or emitted colour
    color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> grid: LitGrid;
@group(1) @binding(0) var<uniform> lit: LitParams;
@group(1) @binding(1) var<storage, read> tris: array<Tri>;
@group(1) @binding(2) var maps: texture_depth_2d_array;

struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
}

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) id: u32) -> VOut {
    var out: VOut;
    out.pos = grid_clip(grid.view, p);
    out.id = id;
    return out;
}

// The CPU ShadowMap::visible rule: false behind the light's hemisphere; else the face with
// the largest depth z, its texel, and z <= stored + bias with bias = BIAS_TEXELS * texel
// footprint * (1 + tan theta) + 1e-6 z (tan theta of the receiver's tilt, capped).
fn visible(p: vec3<f32>, np: vec3<f32>, y: vec3<f32>, layer0: u32) -> bool {
    let v = p - y;
    if (dot(v, lit.light_n.xyz) < 0.0) {
        return false;
    }
    var k = 0u;
    var z = dot(v, lit.faces[0].f.xyz);
    for (var q = 1u; q < 5u; q = q + 1u) {
        let zq = dot(v, lit.faces[q].f.xyz);
        if (zq > z) {
            k = q;
            z = zq;
        }
    }
    if (z <= 0.0) {
        return true;
    }
    let res = lit.shadow.w;
    let sx = dot(v, lit.faces[k].r.xyz) / z;
    let sy = dot(v, lit.faces[k].d.xyz) / z;
    let half = 0.5 * res;
    let ires = u32(res);
    var rows = ires;
    if (k > 0u) {
        rows = side_rows(ires);
    }
    let i = min(u32(max(floor(half * (sx + 1.0)), 0.0)), ires - 1u);
    let j = min(u32(max(floor(half * (sy + 1.0)), 0.0)), rows - 1u);
    let d = textureLoad(maps, vec2<u32>(i, j), layer0 + k, 0);
    if (d <= 0.0) {
        return true;
    }
    let stored = lit.shadow.z / d;
    let c = max(abs(dot(np, v)) / length(v), 1e-6);
    let tan_t = min(sqrt(max(1.0 - c * c, 0.0)) / c, lit.shadow.y);
    let texel = z * (2.0 / res) * (1.0 + sx * sx + sy * sy);
    let bias = lit.shadow.x * texel * (1.0 + tan_t) + 1e-6 * z;
    return z <= stored + bias;
}

// Rows of a side face that lookups reach (the upper half and the centre row).
fn side_rows(res: u32) -> u32 {
    return min(res, res / 2u + 1u);
}

@fragment
fn fs(in: VOut) -> @location(0) vec4<f32> {
    let t = tris[in.id];
    if (t.v0.w == 0.0) {
        return t.color;
    }
    let pos = grid_position(grid.view, in.pos.xy);
    let dir = lit.d0.xyz + pos.x * lit.dx.xyz + pos.y * lit.dy.xyz;
    let eye = lit.eye.xyz;
    let den = dot(t.n.xyz, dir);
    var s = 0.0;
    if (den != 0.0) {
        s = dot(t.n.xyz, t.v0.xyz - eye) / den;
    }
    let p = eye + s * dir;
    var n = t.n.xyz;
    if (den > 0.0) {
        n = -n;
    }
    let black = vec4<f32>(0.0, 0.0, 0.0, t.color.w);
    let y = grid.light.xyz;
    if (!visible(p, n, y, grid.layer.x)) {
        return black;
    }
    // rho / pi * L * A * cos cos' / r^2: the one-sample estimate of the CPU renderer
    let dl = y - p;
    let r2 = dot(dl, dl);
    let r = sqrt(r2);
    let cq = dot(n, dl) / r;
    let cl = -dot(lit.light_n.xyz, dl) / r;
    if (!(cq > 0.0 && cl > 0.0 && r2 > 0.0)) {
        return black;
    }
    let g = cq * cl / r2 * lit.light_n.w;
    return vec4<f32>(t.color.xyz * lit.radiance.xyz * g, t.color.w);
}
