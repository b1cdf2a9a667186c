// One regular grid of a triangle scene rendered as a low-resolution image: the projection
// maps the grid's sample position offset + (a, b) * spacing (screen pixels) to the centre of
// low-resolution pixel (a, b), so the rasterizer samples the scene exactly where the CPU
// renderer does.

struct GridView {
    offset: vec2<f32>,
    spacing: vec2<f32>,
    // low-resolution size (the viewport) in pixels
    size: vec2<f32>,
    // depth map: ndc_z = (z - zrange.x) * zrange.y + zbias.x (identity for z in [0, 1))
    zrange: vec2<f32>,
    zbias: vec2<f32>,
    pad: vec2<f32>,
}

@group(0) @binding(0) var<uniform> view: GridView;

struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) color: vec4<f32>,
}

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) color: vec4<f32>) -> VOut {
    let u = (p.x - view.offset.x) / view.spacing.x + 0.5;
    let v = (p.y - view.offset.y) / view.spacing.y + 0.5;
    var out: VOut;
    out.pos = vec4<f32>(2.0 * u / view.size.x - 1.0, 1.0 - 2.0 * v / view.size.y, (p.z - view.zrange.x) * view.zrange.y + view.zbias.x, 1.0);
    out.color = color;
    return out;
}

@fragment
fn fs(in: VOut) -> @location(0) vec4<f32> {
    return in.color;
}
