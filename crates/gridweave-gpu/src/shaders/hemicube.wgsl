// The lookup of a hemicube shadow map (shadow.wgsl renders its 5 faces). Face F is tile
// F mod tiles^2 of layer F / tiles^2, tiles x tiles tiles a layer. The shader that includes
// this declares the map array as `maps: texture_depth_2d_array`.

// Rows of a side face: its upper half, where the hemisphere is.
fn side_rows(res: u32) -> u32 {
    return (res + 1u) / 2u;
}

// The CPU ShadowMap::visible rule for a receiver at v from the light (v = p - light) with
// unit normal np, a light facing unit n with tangents t1, t2 = n x t1 (the frame of the Rust
// `hemicube`: face 0 along n with right t1 and down t2, faces 1-4 along t1, -t1, t2, -t2 with
// down -n and right down x forward), stored as faces face0..: false behind the light's
// hemisphere; else the face with the largest depth z (the first on a tie), its texel, and
// z <= stored + bias with bias = BIAS_TEXELS * (z * texel + the change of the receiver's own
// plane's depth over one texel) + 1e-6 z, texel = 2 / res in tangent units, the receiver's
// tilt capped at MAX_SLOPE. shadow: bias in texels, MAX_SLOPE, near distance, face side in
// texels.
fn hemicube_visible(v: vec3<f32>, np: vec3<f32>, n: vec3<f32>, t1: vec3<f32>, t2: vec3<f32>, face0: u32, shadow: vec4<f32>, tiles: u32) -> bool {
    let a = dot(v, n);
    if (a < 0.0) {
        return false;
    }
    let b = dot(v, t1);
    let c = dot(v, t2);
    // (depth, right, down) along each face: r . v and d . v from the frame
    // the receiver's normal in the same frame: its components along each face's r and d
    let na = dot(np, n);
    let nb = dot(np, t1);
    let nc = dot(np, t2);
    var k = 0u;
    var z = a;
    var rx = b;
    var dy = c;
    var nr = nb;
    var nd = nc;
    if (b > z) {
        k = 1u;
        z = b;
        rx = -c;
        dy = -a;
        nr = -nc;
        nd = -na;
    }
    if (-b > z) {
        k = 2u;
        z = -b;
        rx = c;
        dy = -a;
        nr = nc;
        nd = -na;
    }
    if (c > z) {
        k = 3u;
        z = c;
        rx = b;
        dy = -a;
        nr = nb;
        nd = -na;
    }
    if (-c > z) {
        k = 4u;
        z = -c;
        rx = -b;
        dy = -a;
        nr = -nb;
        nd = -na;
    }
    if (z <= 0.0) {
        return true;
    }
    let res = shadow.w;
    let sx = rx / z;
    let sy = dy / z;
    let half = 0.5 * res;
    let ires = u32(res);
    var rows = ires;
    if (k > 0u) {
        rows = side_rows(ires);
    }
    let i = min(u32(max(floor(half * (sx + 1.0)), 0.0)), ires - 1u);
    let j = min(u32(max(floor(half * (sy + 1.0)), 0.0)), rows - 1u);
    let face = face0 + k;
    let per_layer = tiles * tiles;
    let t = face % per_layer;
    let d = textureLoad(maps, vec2<u32>((t % tiles) * ires + i, (t / tiles) * ires + j), face / per_layer, 0);
    if (d <= 0.0) {
        return true;
    }
    let stored = shadow.z / d;
    // the receiver's plane seen through this face has 1/z affine in the tangents with
    // gradient (np.r, np.d) / (np.v): over one texel its depth changes by
    // z^2 texel |(np.r, np.d)| / |np.v| (the CPU ShadowMap's rule)
    let texel = 2.0 / res;
    let len = length(v);
    let cos_t = max(abs(dot(np, v)) / len, 1.0 / sqrt(1.0 + shadow.y * shadow.y));
    let slope = z * z * texel * sqrt(nr * nr + nd * nd) / (len * cos_t);
    let bias = shadow.x * (z * texel + slope) + 1e-6 * z;
    return z <= stored + bias;
}
