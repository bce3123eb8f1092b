//! The sensor wire formats by name, one definition for the CLI flags, the config files and
//! the daemon's port readers: sidescan `81s`/`xtf`, DVL `pd0`/`wrz`.

use serde::{Deserialize, Serialize};

use crate::nav::DvlRecord;
use crate::sonar::Ping;
use crate::stream::{Decoder, DropCounts};

/// Sidescan wire formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum SonarFormat {
    /// Imagenex SportScan `.81S` records (and bare `IGX` head replies).
    #[serde(rename = "81s")]
    #[value(name = "81s")]
    S81,
    /// eXtended Triton Format.
    #[serde(rename = "xtf")]
    Xtf,
}

/// DVL wire formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum DvlFormat {
    /// Teledyne RDI PD0 binary ensembles.
    Pd0,
    /// Water Linked A50 `wrz` sentences.
    Wrz,
}

impl SonarFormat {
    /// A fresh streaming decoder for this format.
    pub fn decoder(self) -> Box<dyn Decoder<Record = Ping> + Send> {
        match self {
            SonarFormat::S81 => Box::new(crate::sonar::s81::S81Decoder::s81()),
            SonarFormat::Xtf => Box::new(crate::sonar::xtf::XtfDecoder::xtf()),
        }
    }

    /// The format's name as written on the command line and in the configuration (`81s`, `xtf`).
    pub fn name(self) -> &'static str {
        match self {
            SonarFormat::S81 => "81s",
            SonarFormat::Xtf => "xtf",
        }
    }
}

impl DvlFormat {
    /// The format's name as written on the command line and in the configuration (`pd0`, `wrz`).
    pub fn name(self) -> &'static str {
        match self {
            DvlFormat::Pd0 => "pd0",
            DvlFormat::Wrz => "wrz",
        }
    }

    /// A fresh streaming decoder of this format's velocity reports (records the track does
    /// not use — Water Linked transducer and position reports — are skipped, not dropped).
    pub fn decoder(self) -> DvlDecoder {
        match self {
            DvlFormat::Pd0 => DvlDecoder::Pd0(crate::nav::pd0::Pd0Decoder::pd0()),
            DvlFormat::Wrz => DvlDecoder::Wrz(crate::nav::wrz::WrzDecoder::wrz()),
        }
    }
}

/// A DVL decoder of either format, yielding [`DvlRecord`]s.
pub enum DvlDecoder {
    /// Teledyne PD0 ensembles.
    Pd0(crate::nav::pd0::Pd0Decoder),
    /// Water Linked DVL reports.
    Wrz(crate::nav::wrz::WrzDecoder),
}

impl Decoder for DvlDecoder {
    type Record = DvlRecord;
    fn push(&mut self, bytes: &[u8]) {
        match self {
            DvlDecoder::Pd0(d) => d.push(bytes),
            DvlDecoder::Wrz(d) => d.push(bytes),
        }
    }
    fn next_record(&mut self) -> Option<DvlRecord> {
        use crate::nav::wrz::WlReport;
        match self {
            DvlDecoder::Pd0(d) => d.next_record().map(|e| e.dvl),
            DvlDecoder::Wrz(d) => loop {
                match d.next_record()? {
                    WlReport::Velocity { dvl, .. } => return Some(dvl),
                    _ => continue,
                }
            },
        }
    }
    fn finish(&mut self) {
        match self {
            DvlDecoder::Pd0(d) => d.finish(),
            DvlDecoder::Wrz(d) => d.finish(),
        }
    }
    fn drops(&self) -> &DropCounts {
        match self {
            DvlDecoder::Pd0(d) => d.drops(),
            DvlDecoder::Wrz(d) => d.drops(),
        }
    }
    fn buffered(&self) -> usize {
        match self {
            DvlDecoder::Pd0(d) => d.buffered(),
            DvlDecoder::Wrz(d) => d.buffered(),
        }
    }
}
