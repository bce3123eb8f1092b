//! Sidescan sonar: the [`Ping`] type every decoder produces and reconstruction consumes.

/// Navigation and attitude that a sonar record carries about itself (XTF fills most fields,
/// Imagenex `.81S` only position, heading and speed). Angles in degrees, lengths in metres.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PingNav {
    /// Latitude, degrees north (WGS84).
    pub lat: Option<f64>,
    /// Longitude, degrees east (WGS84).
    pub lon: Option<f64>,
    /// Sensor depth below the surface.
    pub depth: Option<f64>,
    /// Sensor altitude above the bed.
    pub altitude: Option<f64>,
    /// Degrees clockwise from true north, `[0, 360)`.
    pub heading: Option<f64>,
    /// Positive bow up.
    pub pitch: Option<f64>,
    /// Positive starboard down.
    pub roll: Option<f64>,
    /// Speed through water, m/s.
    pub speed: Option<f64>,
}

/// One sidescan ping: both sides' echo intensities against slant range.
///
/// Sample `k` of a side of `n` samples covers slant ranges
/// `[r0 + k·dr, r0 + (k+1)·dr)` with `r0 = range_start`, `dr = (range_end − r0) / n`;
/// sample 0 is the one nearest the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Ping {
    /// Microseconds since the Unix epoch.
    pub t_us: u64,
    /// Port-side intensities, nearest first (units of the source; relative only).
    pub port: Vec<f32>,
    /// Starboard-side intensities, nearest first.
    pub starboard: Vec<f32>,
    /// Slant range at the start of sample 0, metres (usually 0).
    pub range_start: f64,
    /// Slant range at the end of the last sample, metres.
    pub range_end: f64,
    /// Acoustic frequency, Hz, when the record says.
    pub frequency_hz: Option<f64>,
    /// Sound speed used by the sonar, m/s, when the record says.
    pub sound_speed: Option<f64>,
    /// What the record says of its own position and attitude.
    pub nav: PingNav,
}

impl Ping {
    /// Slant range at the centre of sample `k` of a side with `n` samples.
    pub fn slant_range_of(&self, k: usize, n: usize) -> f64 {
        let dr = (self.range_end - self.range_start) / n.max(1) as f64;
        self.range_start + (k as f64 + 0.5) * dr
    }
}

pub mod config;
pub mod s81;
pub mod xtf;
pub use config::ReconConfig;
pub mod recon;
