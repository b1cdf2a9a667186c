// Interleaving pass: grid images (layers of a texture array) into the full-resolution image
// with the pixel filter, in the CPU Interleaver's order (grid, then row b, then column a), so
// the f32 sums are the same additions in the same order.
//
// tab holds, for each layer g, two absolute indices tab[2g] (x table) and tab[2g + 1]
// (y table). An axis table over an extent E is E + 1 prefix offsets followed by the
// entries: pairs (low-res index, f32 bits of the 1-D filter factor), computed on the CPU in
// f64 exactly as the CPU interleaver decides which samples reach which pixel. Then two
// bitsets of `words` u32 per column (at xbits) and per row (at ybits): bit g is set when
// layer g has entries there, so a pixel visits only the layers that reach it (on a 4 x 4
// tile at 16 spp, 16 of 256), in ascending order.

struct Params {
    width: u32,
    height: u32,
    layers: u32,
    // 0: box (plain sums and counts), 1: weighted (sum of w * c and of w)
    weighted: u32,
    words: u32,
    xbits: u32,
    ybits: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var layers: texture_2d_array<f32>;
@group(0) @binding(2) var<storage, read> tab: array<u32>;
@group(0) @binding(3) var<storage, read_write> sums: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> weights: array<f32>;

@compute @workgroup_size(8, 8, 1)
fn accumulate(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if (id.x >= w || id.y >= h) {
        return;
    }
    let i = id.x;
    let j = id.y;
    let p = j * w + i;
    var s = sums[p];
    var wt = weights[p];
    let xw = params.xbits + i * params.words;
    let yw = params.ybits + j * params.words;
    for (var wi = 0u; wi < params.words; wi = wi + 1u) {
        var bits = tab[xw + wi] & tab[yw + wi];
        while (bits != 0u) {
            let g = wi * 32u + countTrailingZeros(bits);
            bits = bits & (bits - 1u);
            let xb = tab[2u * g];
            let yb = tab[2u * g + 1u];
            let xs = tab[xb + i];
            let xe = tab[xb + i + 1u];
            let ys = tab[yb + j];
            let ye = tab[yb + j + 1u];
            let xent = xb + w + 1u;
            let yent = yb + h + 1u;
            for (var ey = ys; ey < ye; ey = ey + 1u) {
                let b = tab[yent + 2u * ey];
                let fy = bitcast<f32>(tab[yent + 2u * ey + 1u]);
                for (var ex = xs; ex < xe; ex = ex + 1u) {
                    let a = tab[xent + 2u * ex];
                    let c = textureLoad(layers, vec2<u32>(a, b), g, 0);
                    if (params.weighted == 0u) {
                        s = s + c;
                        wt = wt + 1.0;
                    } else {
                        let fx = bitcast<f32>(tab[xent + 2u * ex + 1u]);
                        let f = fx * fy;
                        if (f > 0.0) {
                            s = s + f * c;
                            wt = wt + f;
                        }
                    }
                }
            }
        }
    }
    sums[p] = s;
    weights[p] = wt;
}

// s - q * n, exactly, for an integer n below 2^12 and q within a few ulp of s / n: q is split
// into two halves of 12 significant bits so both products are exact, the first difference is
// exact by Sterbenz' lemma and the second is a small multiple of ulp(q).
fn residual(s: f32, q: f32, n: f32) -> f32 {
    let qh = bitcast<f32>(bitcast<u32>(q) & 0xFFFFF000u);
    let ql = q - qh;
    return (s - qh * n) - ql * n;
}

// s / n rounded to nearest: Vulkan allows 2.5 ulp for a division, so the quotient is
// corrected against the exact residuals of its neighbours (no ties exist for integer n).
fn div_count(s: f32, n: f32) -> f32 {
    let q0 = s / n;
    if (n == 1.0 || n > 4095.0 || q0 == 0.0 || abs(q0) > 3.0e38 || abs(q0) < 1.0e-37) {
        return q0;
    }
    let a = abs(s);
    let base = bitcast<u32>(abs(q0));
    var best = abs(q0);
    var rb = abs(residual(a, best, n));
    for (var k = 1u; k <= 3u; k = k + 1u) {
        let up = bitcast<f32>(base + k);
        let ru = abs(residual(a, up, n));
        if (ru < rb) {
            best = up;
            rb = ru;
        }
        let dn = bitcast<f32>(base - k);
        let rd = abs(residual(a, dn, n));
        if (rd < rb) {
            best = dn;
            rb = rd;
        }
    }
    return select(best, -best, s < 0.0);
}

@compute @workgroup_size(8, 8, 1)
fn finish(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.width || id.y >= params.height) {
        return;
    }
    let p = id.y * params.width + id.x;
    let wt = weights[p];
    let s = sums[p];
    var out = vec4<f32>(0.0);
    if (wt > 0.0) {
        if (params.weighted == 0u) {
            out = vec4<f32>(div_count(s.x, wt), div_count(s.y, wt), div_count(s.z, wt), div_count(s.w, wt));
        } else {
            out = s / wt;
        }
    }
    sums[p] = out;
}
