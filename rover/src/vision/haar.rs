//! One level of the 2-D Haar transform as a 2 × 2 block step.

/// One Haar level of the `w` × `h` approximation `src` (row-major): the next
/// approximation (block means) into `approx` ((w/2)·(h/2) values) and, when
/// given, |horizontal detail|·`scale` and |vertical detail|·`scale` into `hd` and `vd`.
///
/// For the block (a b / c d): approximation (a+b+c+d)/4, horizontal detail
/// (a+b−c−d)/4 (the rows differ), vertical detail (a−b+c−d)/4 (the columns
/// differ); the diagonal detail is not used. Rows are walked in pairs with
/// plain indexed loops the compiler vectorises, both details in one pass.
pub fn haar_step(
    src: &[f32],
    w: usize,
    h: usize,
    approx: &mut [f32],
    mut hd: Option<&mut [f32]>,
    mut vd: Option<&mut [f32]>,
    scale: f32,
) {
    let half_w = w / 2;
    for y in 0..h / 2 {
        let top = &src[2 * y * w..(2 * y + 1) * w];
        let bottom = &src[(2 * y + 1) * w..(2 * y + 2) * w];
        let row = y * half_w..(y + 1) * half_w;
        let out = &mut approx[row.clone()];
        match (hd.as_deref_mut(), vd.as_deref_mut()) {
            // Both details wanted: one pass over the block row.
            (Some(hd), Some(vd)) => {
                let (hd, vd) = (&mut hd[row.clone()], &mut vd[row]);
                for x in 0..half_w {
                    let (a, b, c, d) = (top[2 * x], top[2 * x + 1], bottom[2 * x], bottom[2 * x + 1]);
                    out[x] = 0.25 * (a + b + c + d);
                    hd[x] = (0.25 * scale * (a + b - c - d)).abs();
                    vd[x] = (0.25 * scale * (a - b + c - d)).abs();
                }
            }
            (hd, vd) => {
                for x in 0..half_w {
                    let (a, b, c, d) = (top[2 * x], top[2 * x + 1], bottom[2 * x], bottom[2 * x + 1]);
                    out[x] = 0.25 * (a + b + c + d);
                }
                if let Some(hd) = hd {
                    for (x, o) in hd[row.clone()].iter_mut().enumerate() {
                        let (a, b, c, d) = (top[2 * x], top[2 * x + 1], bottom[2 * x], bottom[2 * x + 1]);
                        *o = (0.25 * scale * (a + b - c - d)).abs();
                    }
                }
                if let Some(vd) = vd {
                    for (x, o) in vd[row].iter_mut().enumerate() {
                        let (a, b, c, d) = (top[2 * x], top[2 * x + 1], bottom[2 * x], bottom[2 * x + 1]);
                        *o = (0.25 * scale * (a - b + c - d)).abs();
                    }
                }
            }
        }
    }
}
