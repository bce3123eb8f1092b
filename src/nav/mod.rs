//! Navigation: the DVL record type every DVL decoder produces, GPS fixes, and (in submodules)
//! dead reckoning and pose interpolation.

/// A velocity as the DVL reports it, already in the *vehicle-motion* sign convention (the
/// vehicle moving over the bed; PD0's bottom-relative-to-instrument sign is flipped by the
/// decoder). m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Velocity {
    /// Body frame: forward, starboard, down.
    Body([f64; 3]),
    /// Earth frame: east, north, up.
    Earth([f64; 3]),
    /// Along each of the four beams, untransformed.
    Beam([f64; 4]),
}

/// One DVL report (a PD0 ensemble, a Water Linked `wrz` sentence, …).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DvlRecord {
    /// Microseconds since the Unix epoch (the instrument's clock).
    pub t_us: u64,
    /// Ensemble or sequence number, when the format has one.
    pub seq: Option<u32>,
    /// Bottom-track velocity, `None` when the instrument marked it invalid.
    pub velocity: Option<Velocity>,
    /// Range to the bed along each beam's vertical, metres; `None` where the beam has no bottom.
    pub beam_range: [Option<f64>; 4],
    /// Altitude above the bed (mean of valid beam ranges, or as the instrument reports it).
    pub altitude: Option<f64>,
    /// Degrees clockwise from north, `[0, 360)`.
    pub heading: Option<f64>,
    /// Pitch, degrees, as the instrument reports it.
    pub pitch: Option<f64>,
    /// Roll, degrees, as the instrument reports it.
    pub roll: Option<f64>,
    /// Transducer depth below the surface, metres.
    pub depth: Option<f64>,
    /// Figure of merit / velocity standard deviation reported by the instrument, m/s.
    pub velocity_std: Option<f64>,
    /// The beams' geometry when the record states it (a PD0 fixed leader); otherwise
    /// `[recon] dvl_beam_angle_deg` / `dvl_beam_azimuth_deg` apply.
    pub beams: Option<BeamGeometry>,
}

/// A 4-beam Janus head's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamGeometry {
    /// Beam angle from the vertical, degrees.
    pub angle_deg: f64,
    /// Azimuth of beams 1–4, degrees clockwise from the bow.
    pub azimuth_deg: [f64; 4],
}

/// A GPS fix at the surface (from the autopilot link or a sonar record).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    /// Microseconds since the Unix epoch.
    pub t_us: u64,
    /// Latitude, degrees (WGS84).
    pub lat: f64,
    /// Longitude, degrees (WGS84).
    pub lon: f64,
    /// Horizontal accuracy, metres (1σ), when known.
    pub h_acc: Option<f64>,
}

pub mod pd0;
pub mod track;
pub mod wrz;
pub use track::{Pose, Track, TrackConfig};
