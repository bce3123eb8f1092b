//! Blocked dense linear algebra for the exact GP: Cholesky, multi-right-hand-side triangular
//! solves and the inverse from the factor, on column-major `f64` buffers.
//!
//! Unblocked loops run at a few GFlop/s; here every `O(n³)` step is cast as matrix products
//! (`matrixmultiply::dgemm`, SIMD kernels chosen at run time) on blocks of [`NB`] columns,
//! and only `O(n²·NB)` work stays in scalar loops. Independent column blocks are spread over
//! scoped threads; each block's arithmetic does not depend on the thread count, so results are
//! bit-identical for any `threads`.

/// Block width: large enough for the products to dominate, small enough that the scalar
/// panel work (`n²·NB/2`) stays a few percent.
pub const NB: usize = 64;

/// Threads the exact GP uses: the available parallelism (results do not depend on it).
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(8))
}

/// A raw column-major view shared by worker threads that write disjoint columns.
#[derive(Clone, Copy)]
struct Ptr(*mut f64);
// SAFETY: only used to hand disjoint column ranges of one buffer to scoped threads.
unsafe impl Send for Ptr {}
unsafe impl Sync for Ptr {}

impl Ptr {
    /// The pointer (a method, so closures capture the whole `Ptr`, which is `Send`).
    fn get(self) -> *mut f64 {
        self.0
    }
}

/// `C[m×n] += alpha · op(A) · op(B)` with explicit (row, column) strides.
///
/// # Safety
/// Every region must be valid for its shape and strides, and `C` must not overlap `A` or `B`.
#[allow(clippy::too_many_arguments)]
unsafe fn gemm(
    (m, k, n): (usize, usize, usize),
    alpha: f64,
    a: (*const f64, isize, isize),
    b: (*const f64, isize, isize),
    c: (*mut f64, isize, isize),
) {
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    // SAFETY: forwarded from the caller.
    unsafe {
        matrixmultiply::dgemm(
            m, k, n, alpha, a.0, a.1, a.2, b.0, b.1, b.2, 1.0, c.0, c.1, c.2,
        );
    }
}

/// Run `f(block_index)` for `blocks` independent blocks on up to `threads` scoped threads,
/// block `b` on thread `b % threads` (interleaved, so triangular workloads balance).
fn for_blocks(blocks: usize, threads: usize, f: impl Fn(usize) + Sync) {
    let t = threads.clamp(1, blocks.max(1));
    if t == 1 {
        (0..blocks).for_each(f);
        return;
    }
    let f = &f;
    std::thread::scope(|s| {
        for w in 0..t {
            s.spawn(move || (w..blocks).step_by(t).for_each(f));
        }
    });
}

/// Lower Cholesky factor of the symmetric positive definite column-major `n × n` matrix `a`,
/// in place: only the lower triangle is read, the factor is written there (the strict upper
/// triangle is left unspecified). `false` when a pivot is not
/// positive and finite (the contents are then unspecified).
pub fn cholesky(a: &mut [f64], n: usize, threads: usize) -> bool {
    assert_eq!(a.len(), n * n, "cholesky: matrix size");
    let mut k0 = 0;
    while k0 < n {
        let kb = NB.min(n - k0);
        // Panel (diagonal block and everything below it): unblocked right-looking.
        for k in k0..k0 + kb {
            let d = a[k * n + k];
            if !(d > 0.0 && d.is_finite()) {
                return false;
            }
            let d = d.sqrt();
            a[k * n + k] = d;
            let inv = 1.0 / d;
            a[k * n + k + 1..(k + 1) * n]
                .iter_mut()
                .for_each(|v| *v *= inv);
            let (head, tail) = a.split_at_mut((k + 1) * n);
            let colk = &head[k * n..];
            for (jj, colj) in tail.chunks_exact_mut(n).take(k0 + kb - k - 1).enumerate() {
                let j = k + 1 + jj;
                let c = colk[j];
                if c != 0.0 {
                    for (x, y) in colj[j..].iter_mut().zip(&colk[j..]) {
                        *x -= c * y;
                    }
                }
            }
        }
        // Trailing update A22 −= A21·A21ᵀ, lower part, one product per block column.
        let r0 = k0 + kb;
        let nblk = (n - r0).div_ceil(NB);
        let p = Ptr(a.as_mut_ptr());
        for_blocks(nblk, threads, |b| {
            let j0 = r0 + b * NB;
            let jb = NB.min(n - j0);
            // SAFETY: reads columns k0..r0 (the finished panel), writes rows j0.. of columns
            // j0..j0+jb ≥ r0: disjoint from the reads and from every other block's writes.
            unsafe {
                let base = p.get() as *const f64;
                gemm(
                    (n - j0, kb, jb),
                    -1.0,
                    (base.add(k0 * n + j0), 1, n as isize),
                    (base.add(k0 * n + j0), n as isize, 1),
                    (p.get().add(j0 * n + j0), 1, n as isize),
                );
            }
        });
        k0 = r0;
    }
    true
}

/// Forward substitution `X ← L⁻¹X` for a lower-triangular `n × n` factor `l` (leading
/// dimension `ldl`) and `m` right-hand sides `x` (leading dimension `ldx`), single-threaded.
///
/// # Safety
/// `l` and `x` must be valid for their shapes and must not overlap.
unsafe fn trsm_lower(l: *const f64, ldl: usize, n: usize, x: *mut f64, ldx: usize, m: usize) {
    let mut k0 = 0;
    while k0 < n {
        let kb = NB.min(n - k0);
        // SAFETY: indices stay inside the n × n factor and the n × m right-hand sides.
        unsafe {
            for c in 0..m {
                let xc = x.add(c * ldx);
                for i in k0..k0 + kb {
                    let li = l.add(i * ldl);
                    let v = *xc.add(i) / *li.add(i);
                    *xc.add(i) = v;
                    if v != 0.0 {
                        for r in i + 1..k0 + kb {
                            *xc.add(r) -= *li.add(r) * v;
                        }
                    }
                }
            }
            let r0 = k0 + kb;
            gemm(
                (n - r0, kb, m),
                -1.0,
                (l.add(k0 * ldl + r0), 1, ldl as isize),
                (x.add(k0) as *const f64, 1, ldx as isize),
                (x.add(r0), 1, ldx as isize),
            );
        }
        k0 += kb;
    }
}

/// `X ← L⁻¹X` for the column-major lower factor `l` (`n × n`) and `x` of `m = x.len()/n`
/// right-hand sides, column blocks spread over `threads`.
pub fn solve_lower(l: &[f64], n: usize, x: &mut [f64], threads: usize) {
    assert_eq!(l.len(), n * n, "solve_lower: factor size");
    assert_eq!(x.len() % n.max(1), 0, "solve_lower: right-hand sides");
    if n == 0 {
        return;
    }
    let m = x.len() / n;
    // Enough columns per block for the products to be efficient.
    let cb = 128usize;
    let p = Ptr(x.as_mut_ptr());
    for_blocks(m.div_ceil(cb), threads, |b| {
        let c0 = b * cb;
        let mc = cb.min(m - c0);
        // SAFETY: block b owns columns c0..c0+mc of x; l is only read.
        unsafe { trsm_lower(l.as_ptr(), n, n, p.get().add(c0 * n), n, mc) };
    });
}

/// `x ← L⁻ᵀ x` for the column-major lower factor `l` (`n × n`), one right-hand side.
pub fn solve_upper_transposed(l: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[i * n..(i + 1) * n];
        let s: f64 = col[i + 1..]
            .iter()
            .zip(&x[i + 1..])
            .map(|(a, b)| a * b)
            .sum();
        x[i] = (x[i] - s) / col[i];
    }
}

/// Lower triangle of `(L·Lᵀ)⁻¹` from the lower Cholesky factor `l`, as a full column-major
/// `n × n` buffer (strict upper triangle zero): `Y = L⁻¹`, then `K⁻¹ = YᵀY`.
pub fn inverse_from_cholesky(l: &[f64], n: usize, threads: usize) -> Vec<f64> {
    assert_eq!(l.len(), n * n, "inverse: factor size");
    let nblk = n.div_ceil(NB);
    // Y = L⁻¹, column block J solved only on rows ≥ j0 (above them it is zero).
    let mut y = vec![0.0; n * n];
    for j in 0..n {
        y[j * n + j] = 1.0;
    }
    let py = Ptr(y.as_mut_ptr());
    for_blocks(nblk, threads, |b| {
        let j0 = b * NB;
        let jb = NB.min(n - j0);
        // SAFETY: block b owns columns j0..j0+jb of y; l is only read.
        unsafe {
            trsm_lower(
                l.as_ptr().add(j0 * n + j0),
                n,
                n - j0,
                py.get().add(j0 * n + j0),
                n,
                jb,
            )
        };
    });
    // Lower blocks C[I, J] = Y[i0.., I]ᵀ · Y[i0.., J] for I ≥ J (Y is zero above the diagonal).
    let mut c = vec![0.0; n * n];
    let pc = Ptr(c.as_mut_ptr());
    let y = &y;
    for_blocks(nblk, threads, |bj| {
        let j0 = bj * NB;
        let jb = NB.min(n - j0);
        for bi in bj..nblk {
            let i0 = bi * NB;
            let ib = NB.min(n - i0);
            // SAFETY: block column bj of c is written only here; y is only read.
            unsafe {
                gemm(
                    (ib, n - i0, jb),
                    1.0,
                    (y.as_ptr().add(i0 * n + i0), n as isize, 1),
                    (y.as_ptr().add(j0 * n + i0), 1, n as isize),
                    (pc.get().add(j0 * n + i0), 1, n as isize),
                );
            }
        }
    });
    // The diagonal blocks were computed whole; clear their strict upper triangles.
    for j in 0..n {
        for i in (j / NB) * NB..j {
            c[j * n + i] = 0.0;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded SPD matrix: a kernel matrix on scattered points plus a little noise.
    fn spd(n: usize) -> Vec<f64> {
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|i| ((i as f64 * 7.31) % 50.0, (i as f64 * 3.17) % 37.0))
            .collect();
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                let d2 = (pts[i].0 - pts[j].0).powi(2) + (pts[i].1 - pts[j].1).powi(2);
                a[j * n + i] = 2.0 * (-0.5 * d2 / 16.0).exp() + if i == j { 0.01 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn blocked_cholesky_solve_and_inverse_match_nalgebra() {
        // Sizes around the block width, and one with several blocks.
        for n in [1, 5, 63, 64, 65, 200] {
            let a = spd(n);
            let na = nalgebra::DMatrix::from_column_slice(n, n, &a);
            let want = nalgebra::Cholesky::new(na.clone()).unwrap();
            for threads in [1, 3] {
                let mut l = a.clone();
                assert!(cholesky(&mut l, n, threads));
                let wl = want.l();
                for j in 0..n {
                    for i in j..n {
                        assert!((l[j * n + i] - wl[(i, j)]).abs() < 1e-10, "n {n} L {i} {j}");
                    }
                }
                // Strict upper triangle is not used: clear it for the solves.
                for j in 0..n {
                    for i in 0..j {
                        l[j * n + i] = 0.0;
                    }
                }
                let m = 150;
                let b: Vec<f64> = (0..n * m)
                    .map(|k| ((k * 37) % 101) as f64 / 50.0 - 1.0)
                    .collect();
                let mut x = b.clone();
                solve_lower(&l, n, &mut x, threads);
                let nb = nalgebra::DMatrix::from_column_slice(n, m, &b);
                let wx = wl.solve_lower_triangular(&nb).unwrap();
                for (k, v) in x.iter().enumerate() {
                    assert!((v - wx[(k % n, k / n)]).abs() < 1e-8, "n {n} solve {k}");
                }
                let inv = inverse_from_cholesky(&l, n, threads);
                let winv = want.inverse();
                for j in 0..n {
                    for i in 0..n {
                        let w = if i >= j { winv[(i, j)] } else { 0.0 };
                        assert!(
                            (inv[j * n + i] - w).abs() < 1e-7 * (1.0 + w.abs()),
                            "n {n} inverse {i} {j}: {} vs {w}",
                            inv[j * n + i]
                        );
                    }
                }
            }
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut bad, 2, 1));
    }
}
