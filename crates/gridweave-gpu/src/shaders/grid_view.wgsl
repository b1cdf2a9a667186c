// One regular grid of a triangle scene rendered as a low-resolution image: the projection
// maps the grid's sample position offset + (a, b) * spacing (screen pixels) to the centre of
// low-resolution pixel (a, b), so the rasterizer samples the scene exactly where the CPU
// renderer does. Shared by the shaders that draw screen triangles into grid layers.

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

// Clip position of screen point p (pixels, depth) in the grid's low-resolution image.
fn grid_clip(view: GridView, p: vec3<f32>) -> vec4<f32> {
    let u = (p.x - view.offset.x) / view.spacing.x + 0.5;
    let v = (p.y - view.offset.y) / view.spacing.y + 0.5;
    return vec4<f32>(2.0 * u / view.size.x - 1.0, 1.0 - 2.0 * v / view.size.y, (p.z - view.zrange.x) * view.zrange.y + view.zbias.x, 1.0);
}

// The screen position of the grid sample a fragment at frag_xy (pixel centre a + 0.5,
// b + 0.5) stands for: offset + (a, b) * spacing.
fn grid_position(view: GridView, frag_xy: vec2<f32>) -> vec2<f32> {
    return view.offset + (frag_xy - vec2<f32>(0.5)) * view.spacing;
}
