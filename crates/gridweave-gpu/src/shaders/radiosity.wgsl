// Instant radiosity: each pixel's irradiance from one batch of virtual point lights, added to
// the sum of the batches before (hemicube.wgsl comes first). A pixel with a Lambertian
// surface point sums the VPLs of its own subset (a contiguous range of the batch), each
// flux' * V * cos theta_v cos theta_p / max(r^2, floor2), flux' = flux * subset weight / pi,
// V from the VPL's hemicube shadow map: the terms and the order of the CPU renderer.

struct RadParams {
    width: u32,
    height: u32,
    // pixel classes' subsets: subset s is VPLs ranges[s].x .. ranges[s].y of this batch
    subsets: u32,
    // shadow-map tiles per layer side
    tiles: u32,
    // bias in texels, largest slope factor, near distance, face side in texels
    shadow: vec4<f32>,
    // x: the squared distance floor of the clamped geometry term
    floor2: vec4<f32>,
}

struct Pixel {
    // xyz: surface point; w: the subset that shades it, -1 where no Lambertian surface
    p: vec4<f32>,
    // xyz: unit normal facing the camera
    n: vec4<f32>,
}

struct GpuVpl {
    // xyz: position
    pos: vec4<f32>,
    // xyz: unit normal
    n: vec4<f32>,
    // rgb: flux times the subset's weight over pi
    flux: vec4<f32>,
    // the hemicube's tangents t1, t2 = n x t1 (hemicube.wgsl)
    t1: vec4<f32>,
    t2: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: RadParams;
@group(0) @binding(1) var<storage, read> pixels: array<Pixel>;
@group(0) @binding(2) var<storage, read> vpls: array<GpuVpl>;
@group(0) @binding(3) var<storage, read_write> irr: array<vec4<f32>>;
@group(0) @binding(4) var maps: texture_depth_2d_array;
@group(0) @binding(5) var<storage, read> ranges: array<vec2<u32>>;

@compute @workgroup_size(8, 8, 1)
fn accumulate(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.width || id.y >= params.height) {
        return;
    }
    let k = id.y * params.width + id.x;
    let px = pixels[k];
    if (px.p.w < 0.0) {
        return;
    }
    var e = irr[k].xyz;
    let range = ranges[u32(px.p.w)];
    for (var q = range.x; q < range.y; q = q + 1u) {
        let v = vpls[q];
        let d = px.p.xyz - v.pos.xyz;
        let r2 = dot(d, d);
        let r = sqrt(r2);
        let cv = dot(v.n.xyz, d) / r;
        let cx = -dot(px.n.xyz, d) / r;
        if (!(cv > 0.0 && cx > 0.0)) {
            continue;
        }
        if (!hemicube_visible(d, px.n.xyz, v.n.xyz, v.t1.xyz, v.t2.xyz, 5u * q, params.shadow, params.tiles)) {
            continue;
        }
        e = e + v.flux.xyz * (cv * cx / max(r2, params.floor2.x));
    }
    irr[k] = vec4<f32>(e, 0.0);
}
