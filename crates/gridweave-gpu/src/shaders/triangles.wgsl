// Flat-coloured screen triangles into a grid layer (grid_view.wgsl comes first).

@group(0) @binding(0) var<uniform> view: GridView;

struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) color: vec4<f32>,
}

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) color: vec4<f32>) -> VOut {
    var out: VOut;
    out.pos = grid_clip(view, p);
    out.color = color;
    return out;
}

@fragment
fn fs(in: VOut) -> @location(0) vec4<f32> {
    return in.color;
}
