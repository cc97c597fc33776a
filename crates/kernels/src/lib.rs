//! CPU matrix kernels for inference on a few rows at a time (a short command's tokens in the
//! sentence embedder, one 50 Hz tick of the behavior transformer): `y = x · wᵀ (+ bias)` for
//! row-major `x` `(rows, k)` and `w` `(outs, k)`, the shape of a linear layer (`w` is
//! `(out, in)` as stored in checkpoints) and of attention scores, and [`Linear`], a layer held
//! as plain vectors with its weights in f32 or rounded to f16.
//!
//! Why not gemm: for a few rows, candle's gemm re-packs the whole weight matrix on every call
//! and reaches about 30 GFLOP/s on one core. This kernel reads each weight row in place and
//! keeps a tile of outputs in registers: 3 weight rows and up to 8 input rows (AVX-512; 4 with
//! AVX2 + FMA) are multiplied lane-wise over `k` in chunks of 16 (8) floats, then each
//! accumulator is summed across its lanes in a fixed order. Up to 8 rows are one tile high, so
//! every weight is read once per call; for such inputs the time is set by the memory traffic
//! of the weights (half of it in f16). Other CPUs get a portable scalar loop.
//!
//! Guarantees: every output element is computed by the same sequence of operations whatever the
//! number of rows, so a row's result does not depend on the other rows in the call (batch ==
//! single, bit for bit, on one machine). Shapes are checked before any work ([`ShapeError`]);
//! all indexing is bounds-checked slicing; `unsafe` is limited to unaligned SIMD loads from
//! checked slices and to calling the feature-specific kernels after runtime detection.

/// Matrices whose shapes do not fit together (a caller's bug or a misshapen weight file).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("matrix shapes do not fit: {0}")]
pub struct ShapeError(String);

/// A weight element type: `f32`, or `f16` (half the memory traffic, converted to f32 in the
/// kernel; all arithmetic is f32).
pub trait Element: Copy + Sync + 'static {
    /// The value as f32.
    fn to_f32(self) -> f32;
}

impl Element for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
}

impl Element for half::f16 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        half::f16::to_f32(self)
    }
}

impl Element for i8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
}

/// A row-major matrix view: `rows` rows of `cols` values, row `r` starting at `r * stride`.
pub struct Mat<'a, E = f32> {
    /// The values; row `r` is `data[r * stride..r * stride + cols]`.
    pub data: &'a [E],
    /// Number of rows.
    pub rows: usize,
    /// Values per row.
    pub cols: usize,
    /// Distance between row starts.
    pub stride: usize,
}

impl<E> Clone for Mat<'_, E> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<E> Copy for Mat<'_, E> {}

impl<'a, E> Mat<'a, E> {
    /// A contiguous `(rows, cols)` matrix.
    pub fn new(data: &'a [E], rows: usize, cols: usize) -> Self {
        Self {
            data,
            rows,
            cols,
            stride: cols,
        }
    }

    fn row(&self, r: usize) -> &'a [E] {
        &self.data[r * self.stride..r * self.stride + self.cols]
    }

    /// Whether every row lies inside `data`.
    fn fits(&self) -> bool {
        self.rows == 0
            || (self.rows - 1)
                .checked_mul(self.stride)
                .and_then(|start| start.checked_add(self.cols))
                .is_some_and(|end| end <= self.data.len())
    }
}

/// A mutable row-major output: row `r` of `cols` values starts at `r * stride`.
pub struct MatMut<'a> {
    /// The values written.
    pub data: &'a mut [f32],
    /// Distance between row starts.
    pub stride: usize,
}

/// Whether [`matmul_t`] has a SIMD kernel for this CPU (AVX-512F, or AVX2 with FMA and F16C);
/// without one it runs portable scalar code, slower than candle's gemm.
pub fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            || (std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
                && std::arch::is_x86_feature_detected!("f16c"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `y[r][o] = bias[o] + Σ_c x[r][c] · w[o][c]` for `r < x.rows`, `o < w.rows`.
///
/// # Errors
/// [`ShapeError`] if `x.cols != w.cols`, a row of `x` or `w` lies outside its data, `bias` is
/// shorter than `w.rows`, or `y` cannot hold `x.rows` rows of `w.rows` values; nothing is
/// written then.
pub fn matmul_t<E: SimdElement>(
    x: Mat<'_>,
    w: Mat<'_, E>,
    bias: Option<&[f32]>,
    y: &mut MatMut<'_>,
) -> Result<(), ShapeError> {
    check_shapes(&x, &w, bias, y)?;
    run_tiles(x, w, bias, y);
    Ok(())
}

fn check_shapes<E>(
    x: &Mat<'_>,
    w: &Mat<'_, E>,
    bias: Option<&[f32]>,
    y: &MatMut<'_>,
) -> Result<(), ShapeError> {
    if x.cols != w.cols {
        return Err(ShapeError(format!(
            "inputs of {} values for weight rows of {}",
            x.cols, w.cols
        )));
    }
    for (what, fits, rows, stride, len) in [
        ("inputs", x.fits(), x.rows, x.stride, x.data.len()),
        ("weights", w.fits(), w.rows, w.stride, w.data.len()),
    ] {
        if !fits {
            return Err(ShapeError(format!(
                "{rows} rows of {} {what} every {stride} values do not fit in {len}",
                x.cols
            )));
        }
    }
    if let Some(bias) = bias
        && bias.len() < w.rows
    {
        return Err(ShapeError(format!(
            "a bias of {} values for {} outputs",
            bias.len(),
            w.rows
        )));
    }
    let output = Mat {
        data: &*y.data,
        rows: x.rows,
        cols: w.rows,
        stride: y.stride,
    };
    if (x.rows > 1 && y.stride < w.rows) || !output.fits() {
        return Err(ShapeError(format!(
            "an output of {} values every {} cannot hold {} rows of {}",
            y.data.len(),
            y.stride,
            x.rows,
            w.rows
        )));
    }
    Ok(())
}

/// The kernel for this CPU, on shapes [`check_shapes`] accepted.
fn run_tiles<E: SimdElement>(x: Mat<'_>, w: Mat<'_, E>, bias: Option<&[f32]>, y: &mut MatMut<'_>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked just above), the only feature
            // `x86::tiles_avx512` is compiled for.
            return unsafe { x86::tiles_avx512(x, w, bias, y) };
        }
        if std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("f16c")
        {
            // SAFETY: the CPU supports AVX2, FMA and F16C (checked just above).
            return unsafe { x86::tiles_avx2(x, w, bias, y) };
        }
    }
    tiles::<E, Portable, 4, 4>(x, w, bias, y);
}

#[cfg(target_arch = "x86_64")]
pub use x86::SimdElement;

/// Off x86 there are no SIMD kernels: every element qualifies.
#[cfg(not(target_arch = "x86_64"))]
pub trait SimdElement: Element {}

#[cfg(not(target_arch = "x86_64"))]
impl<E: Element> SimdElement for E {}

/// The precision a [`Linear`] keeps its weights in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// As given.
    F32,
    /// Rounded to f16: half the memory traffic; the arithmetic stays f32.
    F16,
    /// Each weight row rounded to 8-bit integers with one f32 scale (its largest magnitude
    /// over 127): a quarter of the memory traffic; the arithmetic stays f32.
    Int8,
}

/// Weights `(out, in)` row-major in the layer's precision.
#[derive(Debug, Clone)]
enum Weights {
    F32(Vec<f32>),
    F16(Vec<half::f16>),
    /// Row `o`'s weights are `values[o] * scales[o]`.
    Int8 {
        values: Vec<i8>,
        scales: Vec<f32>,
    },
}

/// A linear layer `y = x · Wᵀ + b` as plain vectors, for inference on a few rows through
/// [`matmul_t`].
#[derive(Debug, Clone)]
pub struct Linear {
    weight: Weights,
    bias: Option<Vec<f32>>,
    outputs: usize,
    inputs: usize,
}

impl Linear {
    /// A layer of `weight` `(outputs, inputs)` row-major (as stored in checkpoints) and `bias`
    /// (`outputs` values), its weights kept in `precision`.
    ///
    /// # Errors
    /// [`ShapeError`] if `weight` does not hold `outputs * inputs` values or `bias` not
    /// `outputs`.
    pub fn new(
        weight: Vec<f32>,
        bias: Option<Vec<f32>>,
        outputs: usize,
        inputs: usize,
        precision: Precision,
    ) -> Result<Self, ShapeError> {
        if weight.len() != outputs * inputs {
            return Err(ShapeError(format!(
                "{} weights for {outputs} outputs of {inputs} inputs",
                weight.len()
            )));
        }
        if let Some(bias) = &bias
            && bias.len() != outputs
        {
            return Err(ShapeError(format!(
                "a bias of {} values for {outputs} outputs",
                bias.len()
            )));
        }
        let weight = match precision {
            Precision::F32 => Weights::F32(weight),
            Precision::F16 => Weights::F16(weight.into_iter().map(half::f16::from_f32).collect()),
            Precision::Int8 => {
                let scales: Vec<f32> = weight
                    .chunks(inputs.max(1))
                    .map(|row| row.iter().fold(0f32, |m, v| m.max(v.abs())) / 127.0)
                    .collect();
                let values = weight
                    .chunks(inputs.max(1))
                    .zip(&scales)
                    .flat_map(|(row, &scale)| {
                        row.iter().map(move |v| {
                            if scale > 0.0 {
                                (v / scale).round().clamp(-127.0, 127.0) as i8
                            } else {
                                0
                            }
                        })
                    })
                    .collect();
                Weights::Int8 { values, scales }
            }
        };
        Ok(Self {
            weight,
            bias,
            outputs,
            inputs,
        })
    }

    /// Values per input row.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Values per output row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// `x` `(rows, inputs)` row-major → `(rows, outputs)`.
    ///
    /// # Errors
    /// [`ShapeError`] if `x`'s length is not a multiple of the inputs.
    pub fn apply(&self, x: &[f32]) -> Result<Vec<f32>, ShapeError> {
        if self.inputs == 0 || !x.len().is_multiple_of(self.inputs) {
            return Err(ShapeError(format!(
                "{} values are not rows of {} inputs",
                x.len(),
                self.inputs
            )));
        }
        let rows = x.len() / self.inputs;
        let mut y = vec![0f32; rows * self.outputs];
        let x = Mat::new(x, rows, self.inputs);
        let mut out = MatMut {
            data: &mut y,
            stride: self.outputs,
        };
        let bias = self.bias.as_deref();
        match &self.weight {
            Weights::F32(w) => matmul_t(x, Mat::new(w, self.outputs, self.inputs), bias, &mut out)?,
            Weights::F16(w) => matmul_t(x, Mat::new(w, self.outputs, self.inputs), bias, &mut out)?,
            Weights::Int8 { values, scales } => {
                matmul_t(
                    x,
                    Mat::new(values, self.outputs, self.inputs),
                    None,
                    &mut out,
                )?;
                for row in y.chunks_exact_mut(self.outputs) {
                    for (o, value) in row.iter_mut().enumerate() {
                        *value = *value * scales[o] + bias.map_or(0.0, |b| b[o]);
                    }
                }
            }
        }
        Ok(y)
    }
}

/// A tile kernel: the dot products of `R` rows with `O` weight rows, `out[i][j]` for row `i` and
/// weight row `j`. All rows have the same length.
trait Tile<E> {
    fn tile<const R: usize, const O: usize>(xs: [&[f32]; R], ws: [&[E]; O]) -> [[f32; O]; R];
}

/// Walks the output in tiles of `O` outputs (outer, so that their weight rows stay in L1 while
/// all input rows pass) by up to `MAX_R` rows, 1-wide at the output edge, and adds the bias.
/// A short command's 7 tokens fit one tile, so each weight is read once per call.
#[inline(always)]
fn tiles<E, T: Tile<E>, const MAX_R: usize, const O: usize>(
    x: Mat<'_>,
    w: Mat<'_, E>,
    bias: Option<&[f32]>,
    y: &mut MatMut<'_>,
) {
    let mut o = 0;
    while o < w.rows {
        if w.rows - o >= O {
            rows::<E, T, MAX_R, O>(x, std::array::from_fn(|j| w.row(o + j)), o, bias, y);
            o += O;
        } else {
            rows::<E, T, MAX_R, 1>(x, [w.row(o)], o, bias, y);
            o += 1;
        }
    }
}

#[inline(always)]
fn rows<E, T: Tile<E>, const MAX_R: usize, const O: usize>(
    x: Mat<'_>,
    ws: [&[E]; O],
    o0: usize,
    bias: Option<&[f32]>,
    y: &mut MatMut<'_>,
) {
    let mut r = 0;
    while r < x.rows {
        let n = (x.rows - r).min(MAX_R);
        match n {
            8.. => rows_tile::<E, T, 8, O>(x, ws, r, o0, bias, y),
            7 => rows_tile::<E, T, 7, O>(x, ws, r, o0, bias, y),
            6 => rows_tile::<E, T, 6, O>(x, ws, r, o0, bias, y),
            5 => rows_tile::<E, T, 5, O>(x, ws, r, o0, bias, y),
            4 => rows_tile::<E, T, 4, O>(x, ws, r, o0, bias, y),
            3 => rows_tile::<E, T, 3, O>(x, ws, r, o0, bias, y),
            2 => rows_tile::<E, T, 2, O>(x, ws, r, o0, bias, y),
            _ => rows_tile::<E, T, 1, O>(x, ws, r, o0, bias, y),
        }
        r += n.min(8);
    }
}

#[inline(always)]
fn rows_tile<E, T: Tile<E>, const R: usize, const O: usize>(
    x: Mat<'_>,
    ws: [&[E]; O],
    r0: usize,
    o0: usize,
    bias: Option<&[f32]>,
    y: &mut MatMut<'_>,
) {
    let dots = T::tile::<R, O>(std::array::from_fn(|i| x.row(r0 + i)), ws);
    for (i, dots) in dots.iter().enumerate() {
        let start = (r0 + i) * y.stride + o0;
        for (j, (out, dot)) in y.data[start..start + O].iter_mut().zip(dots).enumerate() {
            *out = dot + bias.map_or(0.0, |b| b[o0 + j]);
        }
    }
}

/// Portable kernel, one product at a time, for CPUs without the SIMD kernels.
struct Portable;

impl<E: Element> Tile<E> for Portable {
    fn tile<const R: usize, const O: usize>(xs: [&[f32]; R], ws: [&[E]; O]) -> [[f32; O]; R] {
        let mut dots = [[0f32; O]; R];
        for (i, x) in xs.iter().enumerate() {
            for (j, w) in ws.iter().enumerate() {
                dots[i][j] = x.iter().zip(w.iter()).map(|(a, b)| a * b.to_f32()).sum();
            }
        }
        dots
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! AVX-512 and AVX2 kernels: lane-wise fused multiply-adds over `k` in registers, one
    //! accumulator per (row, weight row), summed across lanes at the end; the `k % lanes`
    //! remainder is added in scalar order after that.

    use std::arch::x86_64::*;

    use super::{Element, Mat, MatMut, Tile, tiles};

    /// A weight element with SIMD loads that widen it to f32 lanes.
    pub trait SimdElement: Element {
        /// 16 elements from `p` as f32.
        ///
        /// # Safety
        /// The CPU has AVX-512F and `p` points to 16 readable elements.
        unsafe fn load16(p: *const Self) -> __m512;

        /// 8 elements from `p` as f32.
        ///
        /// # Safety
        /// The CPU has AVX2 and F16C and `p` points to 8 readable elements.
        unsafe fn load8(p: *const Self) -> __m256;
    }

    impl SimdElement for f32 {
        #[inline(always)]
        unsafe fn load16(p: *const f32) -> __m512 {
            // SAFETY: guaranteed by the caller.
            unsafe { _mm512_loadu_ps(p) }
        }

        #[inline(always)]
        unsafe fn load8(p: *const f32) -> __m256 {
            // SAFETY: guaranteed by the caller.
            unsafe { _mm256_loadu_ps(p) }
        }
    }

    impl SimdElement for half::f16 {
        #[inline(always)]
        unsafe fn load16(p: *const half::f16) -> __m512 {
            // SAFETY: guaranteed by the caller; 16 halves are the 32 bytes read.
            unsafe { _mm512_cvtph_ps(_mm256_loadu_si256(p.cast())) }
        }

        #[inline(always)]
        unsafe fn load8(p: *const half::f16) -> __m256 {
            // SAFETY: guaranteed by the caller; 8 halves are the 16 bytes read.
            unsafe { _mm256_cvtph_ps(_mm_loadu_si128(p.cast())) }
        }
    }

    impl SimdElement for i8 {
        #[inline(always)]
        unsafe fn load16(p: *const i8) -> __m512 {
            // SAFETY: guaranteed by the caller; 16 bytes are read.
            unsafe { _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(_mm_loadu_si128(p.cast()))) }
        }

        #[inline(always)]
        unsafe fn load8(p: *const i8) -> __m256 {
            // SAFETY: guaranteed by the caller (whose kernel is compiled for AVX2); 8 bytes are
            // read.
            unsafe { _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_loadl_epi64(p.cast()))) }
        }
    }

    /// Tiles of up to 8 rows × 3 outputs: 24 accumulators, 3 weight chunks and one input chunk
    /// in the 32 registers.
    #[target_feature(enable = "avx512f")]
    pub(super) fn tiles_avx512<E: SimdElement>(
        x: Mat<'_>,
        w: Mat<'_, E>,
        bias: Option<&[f32]>,
        y: &mut MatMut<'_>,
    ) {
        tiles::<E, Avx512, 8, 3>(x, w, bias, y);
    }

    /// Tiles of up to 4 rows × 3 outputs: 12 accumulators, 3 weight chunks and one input chunk
    /// in the 16 registers.
    #[target_feature(enable = "avx2,fma,f16c")]
    pub(super) fn tiles_avx2<E: SimdElement>(
        x: Mat<'_>,
        w: Mat<'_, E>,
        bias: Option<&[f32]>,
        y: &mut MatMut<'_>,
    ) {
        tiles::<E, Avx2, 4, 3>(x, w, bias, y);
    }

    /// Checks that every row has `k` values and returns their start pointers.
    #[inline(always)]
    fn starts<T, const N: usize>(rows: [&[T]; N], k: usize) -> [*const T; N] {
        for row in rows {
            assert_eq!(row.len(), k, "tile rows differ in length");
        }
        rows.map(<[T]>::as_ptr)
    }

    struct Avx512;

    impl<E: SimdElement> Tile<E> for Avx512 {
        #[inline(always)]
        fn tile<const R: usize, const O: usize>(xs: [&[f32]; R], ws: [&[E]; O]) -> [[f32; O]; R] {
            let k = xs[0].len();
            let body = k - k % 16;
            let xp = starts(xs, k);
            let wp = starts(ws, k);
            // SAFETY (all `unsafe` below): this is only inlined into `tiles_avx512`, compiled
            // for AVX-512F and called only when the CPU has it. Every row holds `k` floats
            // (checked by `starts`) and `c + 16 <= body <= k`, so each unaligned load reads 16
            // floats inside its row.
            let mut acc = [[unsafe { _mm512_setzero_ps() }; O]; R];
            let mut c = 0;
            while c < body {
                let mut wv = [unsafe { _mm512_setzero_ps() }; O];
                for j in 0..O {
                    wv[j] = unsafe { E::load16(wp[j].add(c)) };
                }
                for i in 0..R {
                    let xv = unsafe { _mm512_loadu_ps(xp[i].add(c)) };
                    for j in 0..O {
                        acc[i][j] = unsafe { _mm512_fmadd_ps(xv, wv[j], acc[i][j]) };
                    }
                }
                c += 16;
            }
            let mut dots = [[0f32; O]; R];
            for i in 0..R {
                for j in 0..O {
                    let mut sum = unsafe { _mm512_reduce_add_ps(acc[i][j]) };
                    for t in body..k {
                        sum = xs[i][t].mul_add(ws[j][t].to_f32(), sum);
                    }
                    dots[i][j] = sum;
                }
            }
            dots
        }
    }

    struct Avx2;

    impl<E: SimdElement> Tile<E> for Avx2 {
        #[inline(always)]
        fn tile<const R: usize, const O: usize>(xs: [&[f32]; R], ws: [&[E]; O]) -> [[f32; O]; R] {
            let k = xs[0].len();
            let body = k - k % 8;
            let xp = starts(xs, k);
            let wp = starts(ws, k);
            // SAFETY (all `unsafe` below): this is only inlined into `tiles_avx2`, compiled for
            // AVX2, FMA and F16C and called only when the CPU has them. Every row holds `k` floats
            // (checked by `starts`) and `c + 8 <= body <= k`, so each unaligned load reads 8
            // floats inside its row.
            let mut acc = [[unsafe { _mm256_setzero_ps() }; O]; R];
            let mut c = 0;
            while c < body {
                let mut wv = [unsafe { _mm256_setzero_ps() }; O];
                for j in 0..O {
                    wv[j] = unsafe { E::load8(wp[j].add(c)) };
                }
                for i in 0..R {
                    let xv = unsafe { _mm256_loadu_ps(xp[i].add(c)) };
                    for j in 0..O {
                        acc[i][j] = unsafe { _mm256_fmadd_ps(xv, wv[j], acc[i][j]) };
                    }
                }
                c += 8;
            }
            let mut dots = [[0f32; O]; R];
            for i in 0..R {
                for j in 0..O {
                    let v = acc[i][j];
                    // SAFETY: as above; these are register-only AVX operations.
                    let mut sum = unsafe {
                        let quad =
                            _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
                        let pair = _mm_add_ps(quad, _mm_movehl_ps(quad, quad));
                        _mm_cvtss_f32(_mm_add_ss(pair, _mm_shuffle_ps::<0b01>(pair, pair)))
                    };
                    for t in body..k {
                        sum = xs[i][t].mul_add(ws[j][t].to_f32(), sum);
                    }
                    dots[i][j] = sum;
                }
            }
            dots
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain triple loop, in f64.
    fn reference(
        x: &[f32],
        w: &[f32],
        bias: &[f32],
        rows: usize,
        outs: usize,
        k: usize,
    ) -> Vec<f64> {
        let mut y = vec![0.0; rows * outs];
        for r in 0..rows {
            for o in 0..outs {
                let dot: f64 = (0..k)
                    .map(|c| f64::from(x[r * k + c]) * f64::from(w[o * k + c]))
                    .sum();
                y[r * outs + o] = dot + f64::from(bias[o]);
            }
        }
        y
    }

    #[test]
    fn matches_the_triple_loop_for_every_remainder() {
        let value = |i: usize| ((i * 7919 % 1000) as f32 - 500.0) / 250.0;
        for (rows, outs, k) in [(1, 1, 1), (7, 9, 35), (4, 4, 16), (13, 6, 100), (3, 17, 64)] {
            let x: Vec<f32> = (0..rows * k).map(value).collect();
            let w: Vec<f32> = (0..outs * k).map(|i| value(i + 3)).collect();
            let bias: Vec<f32> = (0..outs).map(|i| value(i + 11)).collect();
            let mut y = vec![0.0; rows * outs];
            matmul_t(
                Mat::new(&x, rows, k),
                Mat::new(&w, outs, k),
                Some(&bias),
                &mut MatMut {
                    data: &mut y,
                    stride: outs,
                },
            )
            .expect("shapes fit");
            let want = reference(&x, &w, &bias, rows, outs, k);
            for (got, want) in y.iter().zip(&want) {
                assert!((f64::from(*got) - want).abs() < 1e-4 * (1.0 + want.abs()));
            }
            // A row alone gives bit for bit what it gives among the others.
            for r in 0..rows {
                let mut alone = vec![0.0; outs];
                matmul_t(
                    Mat::new(&x[r * k..(r + 1) * k], 1, k),
                    Mat::new(&w, outs, k),
                    Some(&bias),
                    &mut MatMut {
                        data: &mut alone,
                        stride: outs,
                    },
                )
                .expect("shapes fit");
                assert_eq!(alone, y[r * outs..(r + 1) * outs]);
            }
        }
    }

    #[test]
    fn shapes_that_do_not_fit_are_errors_and_nothing_is_written() {
        let x = [1.0f32; 6];
        let w = [1.0f32; 6];
        let mut y = [7.0f32; 4];
        let call = |y: &mut [f32], x: Mat<'_>, w: Mat<'_>, bias: Option<&[f32]>, stride: usize| {
            matmul_t(x, w, bias, &mut MatMut { data: y, stride })
        };
        let (x2, x3, w2, w3) = (
            Mat::new(&x, 2, 3),
            Mat::new(&x, 3, 3),
            Mat::new(&w, 2, 3),
            Mat::new(&w, 3, 2),
        );
        assert!(call(&mut y, x2, w3, None, 3).is_err(), "inner sizes differ");
        assert!(
            call(&mut y, x3, w2, None, 2).is_err(),
            "9 inputs in 6 values"
        );
        assert!(call(&mut y, x2, w2, Some(&[0.0]), 2).is_err(), "short bias");
        assert!(call(&mut y, x2, w2, None, 3).is_err(), "output too small");
        assert_eq!(y, [7.0; 4]);
        assert!(call(&mut y, x2, w2, None, 2).is_ok());
        assert_eq!(y, [3.0; 4]);
        assert!(Linear::new(vec![0.0; 5], None, 2, 3, Precision::F32).is_err());
        assert!(Linear::new(vec![0.0; 6], Some(vec![0.0; 3]), 2, 3, Precision::F16).is_err());
        let layer = Linear::new(vec![0.5; 6], Some(vec![1.0, 2.0]), 2, 3, Precision::F16)
            .expect("shapes fit");
        assert!(layer.apply(&[1.0; 4]).is_err());
        assert_eq!(
            layer.apply(&[1.0; 6]).expect("rows of 3"),
            [2.5, 3.5, 2.5, 3.5]
        );
    }

    #[test]
    fn rounded_weights_stay_within_their_rounding_for_every_remainder() {
        let value = |i: usize| ((i * 7919 % 1000) as f32 - 500.0) / 250.0;
        for (rows, outs, k) in [(1, 5, 35), (3, 7, 100), (9, 4, 64), (1, 1, 1)] {
            let x: Vec<f32> = (0..rows * k).map(value).collect();
            let w: Vec<f32> = (0..outs * k).map(|i| value(i + 3)).collect();
            let bias: Vec<f32> = (0..outs).map(|i| value(i + 11)).collect();
            let want = reference(&x, &w, &bias, rows, outs, k);
            for precision in [Precision::F32, Precision::F16, Precision::Int8] {
                let layer = Linear::new(w.clone(), Some(bias.clone()), outs, k, precision)
                    .expect("shapes fit");
                let got = layer.apply(&x).expect("rows of k");
                for (index, (got, want)) in got.iter().zip(&want).enumerate() {
                    let (r, o) = (index / outs, index % outs);
                    let xs = &x[r * k..(r + 1) * k];
                    let row = &w[o * k..(o + 1) * k];
                    let row_max = row.iter().fold(0f32, |m, v| m.max(v.abs()));
                    // Half a step of the rounding per weight, times the input it multiplies.
                    let bound: f32 = match precision {
                        Precision::F32 => 0.0,
                        Precision::F16 => {
                            xs.iter().zip(row).map(|(a, b)| (a * b).abs()).sum::<f32>() / 2048.0
                        }
                        Precision::Int8 => {
                            xs.iter().map(|a| a.abs()).sum::<f32>() * row_max / 254.0
                        }
                    };
                    let error = (f64::from(*got) - want).abs();
                    assert!(
                        error <= 1.01 * f64::from(bound) + 1e-4 * (1.0 + want.abs()),
                        "{precision:?} ({rows}, {outs}, {k}) [{r}][{o}]: {got} against {want}"
                    );
                }
            }
        }
    }
}
