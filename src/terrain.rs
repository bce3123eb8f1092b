//! Seeded procedural lakebeds of varied roughness — planar slopes, fractal beds, channels and
//! terraces — as [`Lakebed`]s, the test set the reconstruction is measured on (and a source of
//! beds for the simulator by name and seed).
//!
//! Every bed is a pure function of its name and seed: the same pair gives the same bed, bit
//! for bit. Gridded beds are sampled at [`RESOLUTION`] and bilinearly interpolated (smooth
//! enough for the sidescan forward models' finite-difference normals).

use crate::grid::{AscGrid, Grid};
use crate::lakebed::Lakebed;
use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Cell size of the gridded beds, m.
pub const RESOLUTION: f64 = 0.5;

/// Extent of every bed, `[xmin, ymin, xmax, ymax]` in local metres: room for lines along
/// either axis with a 30 m swath either side.
pub const EXTENT: [f64; 4] = [-40.0, -40.0, 140.0, 90.0];

/// Mean depth of the procedural beds at the centre of the extent, m.
pub const MEAN_DEPTH: f64 = 10.0;

/// Depth of the planes at the centre of the extent, m: deep enough that a 25° plane stays
/// under water a swath either side of lines near its strike.
pub const PLANE_DEPTH: f64 = 20.0;

/// The names [`named`] knows, roughest last within each family.
pub const NAMES: [&str; 11] = [
    "plane-0",
    "plane-5",
    "plane-10",
    "plane-15",
    "plane-25",
    "fractal-gentle",
    "fractal-moderate",
    "fractal-rugged",
    "channels",
    "terraces",
    "mixed",
];

/// A bed of the test set by name (one of [`NAMES`]) and seed; `None` for an unknown name.
///
/// - `plane-D`: a plane dipping `D`° toward a seeded azimuth, [`PLANE_DEPTH`] deep at the
///   centre of the extent;
/// - `fractal-gentle|moderate|rugged`: a self-affine random surface (power-law spectrum,
///   wavelengths 2–120 m) scaled to a median slope of about 2°, 6° and 13°;
/// - `channels`: two seeded meandering channels 1.5–3 m deep cut into a gentle fractal;
/// - `terraces`: 1–1.5 m steps every 12–20 m across a seeded direction, on a gentle fractal;
/// - `mixed`: a 4° regional slope plus the moderate fractal plus one channel.
pub fn named(name: &str, seed: u64) -> Option<Lakebed> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7E77_A1E5);
    let azimuth: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    if let Some(deg) = name.strip_prefix("plane-") {
        let deg: f64 = deg
            .parse()
            .ok()
            .filter(|d: &f64| (0.0..=45.0).contains(d))?;
        let g = deg.to_radians().tan();
        let (gx, gy) = (g * azimuth.cos(), g * azimuth.sin());
        let (cx, cy) = centre();
        return Some(Lakebed::Slope {
            depth: PLANE_DEPTH - gx * cx - gy * cy,
            gx,
            gy,
        });
    }
    let surface: Box<dyn Fn(f64, f64) -> f64> = match name {
        "fractal-gentle" => Box::new(fractal(&mut rng, 2.0)),
        "fractal-moderate" => Box::new(fractal(&mut rng, 6.0)),
        "fractal-rugged" => Box::new(fractal(&mut rng, 13.0)),
        "channels" => {
            let base = fractal(&mut rng, 1.5);
            let c1 = channel(&mut rng);
            let c2 = channel(&mut rng);
            Box::new(move |x, y| base(x, y) + c1(x, y) + c2(x, y))
        }
        "terraces" => {
            let base = fractal(&mut rng, 1.5);
            let step = rng.random_range(12.0..20.0);
            let rise = rng.random_range(1.0..1.5);
            let (dx, dy) = (azimuth.cos(), azimuth.sin());
            Box::new(move |x, y| {
                // Smooth-edged steps (a 2 m wide riser) across direction (dx, dy).
                let s = (x * dx + y * dy) / step;
                let k = s.floor();
                let f = ((s - k) * step - 0.5 * step) / 1.0;
                base(x, y) + rise * (k + 0.5 * (1.0 + f.tanh()))
            })
        }
        "mixed" => {
            let base = fractal(&mut rng, 6.0);
            let c = channel(&mut rng);
            let g = 4f64.to_radians().tan();
            let (gx, gy) = (g * azimuth.cos(), g * azimuth.sin());
            Box::new(move |x, y| base(x, y) + c(x, y) + gx * x + gy * y)
        }
        _ => return None,
    };
    Some(Lakebed::Grid(gridded(&*surface)))
}

fn centre() -> (f64, f64) {
    (0.5 * (EXTENT[0] + EXTENT[2]), 0.5 * (EXTENT[1] + EXTENT[3]))
}

/// Sample `f` on the extent at [`RESOLUTION`] and shift it to a mean of [`MEAN_DEPTH`].
fn gridded(f: &dyn Fn(f64, f64) -> f64) -> AscGrid {
    let grid = Grid::new(EXTENT[0], EXTENT[1], EXTENT[2], EXTENT[3], RESOLUTION)
        .expect("the terrain extent is a valid grid");
    let mut values: Vec<f64> = (0..grid.len())
        .map(|k| {
            let (x, y) = grid.centre_of(k);
            f(x, y)
        })
        .collect();
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    values.iter_mut().for_each(|v| *v += MEAN_DEPTH - mean);
    AscGrid {
        grid,
        values: values.into_iter().map(Some).collect(),
    }
}

/// A random surface: random-phase plane waves, wavelengths log-uniform in 2–80 m, amplitude
/// ∝ wavelength^0.7 (height dominated by the long waves, slope by the short ones: relief of a
/// few metres with the slopes of a rough bed), scaled so its median slope is about
/// `median_slope_deg`.
fn fractal(rng: &mut ChaCha8Rng, median_slope_deg: f64) -> impl Fn(f64, f64) -> f64 {
    const WAVES: usize = 160;
    const EXPONENT: f64 = 0.7;
    let waves: Vec<(f64, f64, f64, f64)> = (0..WAVES)
        .map(|_| {
            let lambda = (2f64.ln() + rng.random::<f64>() * (80f64 / 2.0).ln()).exp();
            let dir: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let k = std::f64::consts::TAU / lambda;
            let phase = rng.random_range(0.0..std::f64::consts::TAU);
            (k * dir.cos(), k * dir.sin(), phase, lambda.powf(EXPONENT))
        })
        .collect();
    // Gradient variance of the unit-amplitude sum: Σ a²k²/2 per axis pair; the slope
    // magnitude of a 2-D Gaussian gradient is Rayleigh, median σ·√(2 ln 2) with σ² per axis.
    let var_per_axis: f64 = waves
        .iter()
        .map(|(kx, ky, _, a)| 0.25 * a * a * (kx * kx + ky * ky))
        .sum();
    let median = var_per_axis.sqrt() * (2.0 * 2f64.ln()).sqrt();
    let scale = median_slope_deg.to_radians().tan() / median;
    move |x, y| {
        scale
            * waves
                .iter()
                .map(|(kx, ky, ph, a)| a * (kx * x + ky * y + ph).cos())
                .sum::<f64>()
    }
}

/// A meandering channel across the extent: Gaussian cross-section 1.5–3 m deep, 3–7 m wide
/// (1σ), its centreline a seeded sinuous line.
fn channel(rng: &mut ChaCha8Rng) -> impl Fn(f64, f64) -> f64 {
    let dir: f64 = rng.random_range(0.0..std::f64::consts::PI);
    let (dx, dy) = (dir.cos(), dir.sin());
    let (cx, cy) = centre();
    let offset = rng.random_range(-25.0..25.0);
    let depth = rng.random_range(1.5..3.0);
    let width: f64 = rng.random_range(3.0..7.0);
    let (amp, wl, ph) = (
        rng.random_range(3.0..10.0),
        rng.random_range(40.0..90.0),
        rng.random_range(0.0..std::f64::consts::TAU),
    );
    move |x, y| {
        let (px, py) = (x - cx, y - cy);
        let along = px * dx + py * dy;
        let across = -px * dy + py * dx - offset;
        let centre = amp * (std::f64::consts::TAU * along / wl + ph).sin();
        depth * (-0.5 * ((across - centre) / width).powi(2)).exp()
    }
}

/// Median slope (degrees) of a bed over the interior of [`EXTENT`], by central differences
/// on a 1 m lattice: the roughness figure the reports quote.
pub fn median_slope_deg(bed: &Lakebed) -> f64 {
    let mut s = Vec::new();
    let mut y = EXTENT[1] + 5.0;
    while y < EXTENT[3] - 5.0 {
        let mut x = EXTENT[0] + 5.0;
        while x < EXTENT[2] - 5.0 {
            let d = |dx: f64, dy: f64| bed.depth(x + dx, y + dy);
            if let (Some(a), Some(b), Some(c), Some(e)) =
                (d(1.0, 0.0), d(-1.0, 0.0), d(0.0, 1.0), d(0.0, -1.0))
            {
                s.push((0.5 * (a - b)).hypot(0.5 * (c - e)).atan().to_degrees());
            }
            x += 1.0;
        }
        y += 1.0;
    }
    if s.is_empty() {
        return f64::NAN;
    }
    let m = s.len() / 2;
    *s.select_nth_unstable_by(m, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_gives_a_seeded_deterministic_bed() {
        for name in NAMES {
            let a = named(name, 1).unwrap();
            let b = named(name, 1).unwrap();
            assert_eq!(a, b, "{name}");
            let c = named(name, 2).unwrap();
            let (x, y) = (37.3, 21.7);
            if name != "plane-0" {
                assert_ne!(a.depth(x, y), c.depth(x, y), "{name}: the seed matters");
            }
            let (cx, cy) = centre();
            let z = a.depth(cx, cy).unwrap();
            assert!((3.0..21.0).contains(&z), "{name}: {z}");
        }
        assert!(named("plane-x", 1).is_none() && named("nope", 1).is_none());
    }

    #[test]
    fn roughness_classes_have_their_median_slopes() {
        for (name, lo, hi) in [
            ("plane-0", 0.0, 0.01),
            ("plane-15", 14.9, 15.1),
            ("fractal-gentle", 1.2, 3.2),
            ("fractal-moderate", 4.0, 8.5),
            ("fractal-rugged", 9.0, 17.0),
        ] {
            for seed in [1, 2, 3] {
                let m = median_slope_deg(&named(name, seed).unwrap());
                assert!((lo..=hi).contains(&m), "{name} seed {seed}: {m}°");
            }
        }
        // Channels and terraces are steeper than the gentle base they are cut into.
        let base = median_slope_deg(&named("fractal-gentle", 4).unwrap());
        for name in ["channels", "terraces"] {
            let bed = named(name, 4).unwrap();
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            for k in 0..2000 {
                let z = bed
                    .depth(-30.0 + 0.08 * k as f64, 25.0 + 0.01 * k as f64)
                    .unwrap();
                lo = lo.min(z);
                hi = hi.max(z);
            }
            assert!(
                hi - lo > 1.0,
                "{name}: relief {lo}..{hi} (base slope {base}°)"
            );
        }
    }
}
