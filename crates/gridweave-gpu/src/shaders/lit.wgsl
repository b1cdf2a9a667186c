// Soft shadows: one grid of a lit scene (grid_view.wgsl and hemicube.wgsl come first). Each fragment stands
// for one grid sample: the camera ray through the sample's screen position meets the plane
// of the world triangle the rasterizer found there; a shaded (Lambertian) triangle is lit
// by the grid's light sample point when the hemicube shadow map of that point (5 faces in
// the depth array) sees it, with the CPU shadow map's slope-scaled bias.

struct LitGrid {
    view: GridView,
    // xyz: the grid's light sample point
    light: vec4<f32>,
    // x: the first of the grid's 5 shadow-map faces
    layer: vec4<u32>,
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
    // x: shadow-map tiles per layer side
    tiles: vec4<u32>,
    // the hemicube's tangents t1, t2 = n x t1 (hemicube.wgsl)
    t1: vec4<f32>,
    t2: vec4<f32>,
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
    if (!hemicube_visible(p - y, n, lit.light_n.xyz, lit.t1.xyz, lit.t2.xyz, grid.layer.x, lit.shadow, lit.tiles.x)) {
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
