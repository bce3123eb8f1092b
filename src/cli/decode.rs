//! `bathyplan decode`: dump a sonar or DVL log as one CSV row per record, with drop counts —
//! the field engineer's first look at a log.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::config::Config;
use crate::error::InputError;
use crate::formats::{DvlFormat, SonarFormat};
use crate::nav::pd0::{Pd0Decoder, Pd0Ensemble};
use crate::nav::wrz::{WlReport, WrzDecoder};
use crate::nav::{DvlRecord, Velocity};
use crate::sonar::s81::S81Decoder;
use crate::sonar::xtf::XtfDecoder;
use crate::sonar::Ping;
use crate::stream::{iso_utc, Decoder, DropCounts, DropReason};

/// Input formats `decode` reads: the sidescan and DVL formats of [`crate::formats`], under
/// their names there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamFormat {
    /// A sidescan format.
    Sonar(SonarFormat),
    /// A DVL format.
    Dvl(DvlFormat),
}

impl clap::ValueEnum for StreamFormat {
    fn value_variants<'a>() -> &'a [Self] {
        &[
            StreamFormat::Sonar(SonarFormat::Xtf),
            StreamFormat::Sonar(SonarFormat::S81),
            StreamFormat::Dvl(DvlFormat::Pd0),
            StreamFormat::Dvl(DvlFormat::Wrz),
        ]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        match self {
            StreamFormat::Sonar(f) => f.to_possible_value(),
            StreamFormat::Dvl(f) => f.to_possible_value(),
        }
    }
}

impl StreamFormat {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            StreamFormat::Sonar(f) => f.name(),
            StreamFormat::Dvl(f) => f.name(),
        }
    }
}

/// `bathyplan decode`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Log file to decode.
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// Its format.
    #[arg(long, value_enum)]
    pub format: StreamFormat,
    /// CSV to write, one row per record.
    #[arg(long, value_name = "RECORDS.csv")]
    pub out: PathBuf,
}

/// Read `path` in chunks through `dec`, handing each record to `sink`; returns the decoder.
/// Bytes are streamed, never loaded whole; a read error is an error (after the records before
/// it went to `sink`).
pub fn decode_file<D: Decoder>(
    path: &Path,
    mut dec: D,
    sink: impl FnMut(D::Record) -> std::io::Result<()>,
) -> Result<D, InputError> {
    let f = File::open(path).map_err(|e| InputError::io(path, e))?;
    match crate::stream::decode_stream(f, &mut dec, sink) {
        Ok(None) => Ok(dec),
        Ok(Some(e)) | Err(e) => Err(InputError::io(path, e)),
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn time_cols(t_us: u64) -> [String; 2] {
    [
        format!("{}.{:06}", t_us / 1_000_000, t_us % 1_000_000),
        iso_utc(t_us),
    ]
}

const PING_HEADER: &str = "t,time_utc,lat,lon,depth,altitude,heading,pitch,roll,speed,\
range_start,range_end,frequency_hz,sound_speed,port_samples,starboard_samples";

fn ping_row(p: &Ping) -> Vec<String> {
    let n = &p.nav;
    let mut row = time_cols(p.t_us).to_vec();
    row.extend(
        [
            n.lat, n.lon, n.depth, n.altitude, n.heading, n.pitch, n.roll, n.speed,
        ]
        .map(opt),
    );
    row.extend([
        p.range_start.to_string(),
        p.range_end.to_string(),
        opt(p.frequency_hz),
        opt(p.sound_speed),
        p.port.len().to_string(),
        p.starboard.len().to_string(),
    ]);
    row
}

/// Velocity columns: frame name and four components (body: forward, starboard, down;
/// earth: east, north, up; beam: beams 1–4), empty when invalid.
fn velocity_cols(v: Option<Velocity>) -> [String; 5] {
    let f = |x: f64| x.to_string();
    match v {
        None => Default::default(),
        Some(Velocity::Body(b)) => ["body".into(), f(b[0]), f(b[1]), f(b[2]), String::new()],
        Some(Velocity::Earth(e)) => ["earth".into(), f(e[0]), f(e[1]), f(e[2]), String::new()],
        Some(Velocity::Beam(b)) => ["beam".into(), f(b[0]), f(b[1]), f(b[2]), f(b[3])],
    }
}

const DVL_HEADER: &str = "t,time_utc,seq,frame,v1,v2,v3,v4,range1,range2,range3,range4,\
altitude,heading,pitch,roll,depth,velocity_std";

fn dvl_cols(d: &DvlRecord) -> Vec<String> {
    let mut row = time_cols(d.t_us).to_vec();
    row.push(d.seq.map(|s| s.to_string()).unwrap_or_default());
    row.extend(velocity_cols(d.velocity));
    row.extend(d.beam_range.map(opt));
    row.extend(
        [
            d.altitude,
            d.heading,
            d.pitch,
            d.roll,
            d.depth,
            d.velocity_std,
        ]
        .map(opt),
    );
    row
}

const PD0_HEADER_EXTRA: &str = ",error_velocity,coord_frame,temperature,sound_speed,\
corr1,corr2,corr3,corr4,amp1,amp2,amp3,amp4,pg1,pg2,pg3,pg4";

fn pd0_row(e: &Pd0Ensemble) -> Vec<String> {
    let mut row = dvl_cols(&e.dvl);
    row.extend([
        opt(e.error_velocity),
        e.frame.name().to_string(),
        e.temperature.to_string(),
        e.sound_speed.to_string(),
    ]);
    match &e.bottom_track {
        Some(b) => {
            for q in [b.correlation, b.amplitude, b.percent_good] {
                row.extend(q.map(|v| v.to_string()));
            }
        }
        None => row.extend(std::iter::repeat_n(String::new(), 12)),
    }
    row
}

const WL_HEADER: &str = "sentence,t,time_utc,frame,v1,v2,v3,valid,altitude,fom,status,\
beam,beam_velocity,distance,rssi,nsd,north,east,down,pos_std,roll,pitch,yaw";

fn wl_row(r: &WlReport) -> Vec<String> {
    let mut row = vec![String::new(); 23];
    match r {
        WlReport::Velocity { dvl, status, .. } => {
            row[0] = "wrz".into();
            row[1..3].clone_from_slice(&time_cols(dvl.t_us));
            row[3..7].clone_from_slice(&velocity_cols(dvl.velocity)[..4]);
            row[7] = if dvl.velocity.is_some() { "y" } else { "n" }.into();
            row[8] = opt(dvl.altitude);
            row[9] = opt(dvl.velocity_std);
            row[10] = status.to_string();
        }
        WlReport::Transducer(t) => {
            row[0] = "wru".into();
            row[11] = t.id.to_string();
            row[12] = t.velocity.to_string();
            row[13] = opt(t.distance);
            row[14] = t.rssi_dbm.to_string();
            row[15] = t.noise_dbm.to_string();
        }
        WlReport::Position(p) => {
            row[0] = "wrp".into();
            row[1..3].clone_from_slice(&time_cols(p.t_us));
            row[10] = p.status.to_string();
            for (k, v) in [
                p.ned[0], p.ned[1], p.ned[2], p.pos_std, p.roll, p.pitch, p.yaw,
            ]
            .into_iter()
            .enumerate()
            {
                row[16 + k] = v.to_string();
            }
        }
    }
    row
}

/// Per-reason drop counts, one line each, for the summary.
pub fn drop_summary(d: &DropCounts) -> String {
    if d.is_empty() {
        return "  dropped: nothing".into();
    }
    let mut s = String::from("  dropped:");
    for r in DropReason::ALL {
        if d.events(r) > 0 {
            let (e, b) = (d.events(r), d.bytes(r));
            let plural = if e == 1 { "" } else { "s" };
            s += &format!("\n    {:<13} {e} run{plural}, {b} bytes", r.name());
        }
    }
    s
}

/// Earliest and latest record time seen (records without a time are left out).
#[derive(Default)]
struct Span(Option<(u64, u64)>);

impl Span {
    fn add(&mut self, t: u64) {
        if t > 0 {
            let (a, b) = self.0.unwrap_or((t, t));
            self.0 = Some((a.min(t), b.max(t)));
        }
    }
    fn line(&self) -> Option<String> {
        let (a, b) = self.0?;
        Some(format!(
            "  time: {} → {} ({:.1} s)",
            iso_utc(a),
            iso_utc(b),
            (b - a) as f64 * 1e-6
        ))
    }
}

/// Run `bathyplan decode`.
pub fn run(args: Args, _cfg: &Config) -> anyhow::Result<()> {
    let out = File::create(&args.out).map_err(|e| InputError::io(&args.out, e))?;
    let mut w = BufWriter::new(out);
    let mut n = 0usize;
    let mut span = Span::default();
    let mut details = Vec::new();
    let path = args.input.as_path();
    let drops = match args.format {
        StreamFormat::Sonar(sonar) => {
            writeln!(w, "{PING_HEADER}")?;
            let mut with_position = 0;
            let mut sink = |p: Ping| {
                n += 1;
                span.add(p.t_us);
                with_position += usize::from(p.nav.lat.is_some());
                writeln!(w, "{}", ping_row(&p).join(","))
            };
            let drops = if sonar == SonarFormat::Xtf {
                let dec = decode_file(path, XtfDecoder::xtf(), &mut sink)?;
                if let Some(h) = dec.format().header() {
                    let chans: Vec<String> = h
                        .sonar_channels
                        .iter()
                        .map(|&i| {
                            let c = &h.channels[i];
                            format!("{} ({} B/sample)", c.name, c.bytes_per_sample)
                        })
                        .collect();
                    details.push(format!(
                        "  XTF: sonar `{}`, recorded by `{}`; sidescan channels: {}",
                        h.sonar_name,
                        h.recording_program,
                        chans.join(", ")
                    ));
                }
                dec.drops().clone()
            } else {
                decode_file(path, S81Decoder::s81(), &mut sink)?
                    .drops()
                    .clone()
            };
            details.push(format!("  pings with a position: {with_position}"));
            drops
        }
        StreamFormat::Dvl(DvlFormat::Pd0) => {
            writeln!(w, "{DVL_HEADER}{PD0_HEADER_EXTRA}")?;
            let (mut velocity, mut four_beam) = (0, 0);
            let dec = decode_file(path, Pd0Decoder::pd0(), |e| {
                n += 1;
                span.add(e.dvl.t_us);
                velocity += usize::from(e.dvl.velocity.is_some());
                four_beam += usize::from(e.error_velocity.is_some());
                writeln!(w, "{}", pd0_row(&e).join(","))
            })?;
            details.push(format!(
                "  bottom-track velocity in {velocity} ensembles ({four_beam} with all four beams)"
            ));
            dec.drops().clone()
        }
        StreamFormat::Dvl(DvlFormat::Wrz) => {
            writeln!(w, "{WL_HEADER}")?;
            let mut kinds = [0usize; 4];
            let dec = decode_file(path, WrzDecoder::wrz(), |r| {
                n += 1;
                match &r {
                    WlReport::Velocity { dvl, .. } => {
                        span.add(dvl.t_us);
                        kinds[0] += 1;
                        kinds[1] += usize::from(dvl.velocity.is_some());
                    }
                    WlReport::Transducer(_) => kinds[2] += 1,
                    WlReport::Position(p) => {
                        span.add(p.t_us);
                        kinds[3] += 1;
                    }
                }
                writeln!(w, "{}", wl_row(&r).join(","))
            })?;
            details.push(format!(
                "  wrz {} ({} valid), wru {}, wrp {}",
                kinds[0], kinds[1], kinds[2], kinds[3]
            ));
            dec.drops().clone()
        }
    };
    w.flush()
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "{}: {n} {} records → {}",
        path.display(),
        args.format.name(),
        args.out.display()
    );
    for d in details.iter().chain(span.line().as_ref()) {
        println!("{d}");
    }
    println!("{}", drop_summary(&drops));
    let tail = drops.bytes(DropReason::Truncated);
    if tail > 0 {
        println!(
            "  note: the input ends inside a record ({tail} bytes truncated); the {n} complete records before it are kept"
        );
    }
    if n == 0 {
        return Err(InputError::invalid(
            path,
            format!(
                "no {} records found ({} bytes dropped); is --format right?",
                args.format.name(),
                drops.total_bytes()
            ),
        )
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::wrz::{Transducer, WlPosition};

    fn cols(h: &str) -> usize {
        h.split(',').count()
    }

    #[test]
    fn rows_have_as_many_columns_as_headers() {
        let ping = Ping {
            t_us: 1,
            port: vec![],
            starboard: vec![1.0],
            range_start: 0.0,
            range_end: 30.0,
            frequency_hz: None,
            sound_speed: None,
            nav: Default::default(),
        };
        assert_eq!(ping_row(&ping).len(), cols(PING_HEADER));
        let e = Pd0Ensemble {
            dvl: DvlRecord::default(),
            frame: crate::nav::pd0::CoordFrame::Earth,
            n_beams: 4,
            n_cells: 1,
            sound_speed: 1500.0,
            temperature: 10.0,
            error_velocity: None,
            bottom_track: None,
            beam_angle_deg: Some(20.0),
            beams_up: false,
            heading_alignment_deg: 0.0,
        };
        assert_eq!(
            pd0_row(&e).len(),
            cols(DVL_HEADER) + cols(PD0_HEADER_EXTRA) - 1
        );
        let reports = [
            WlReport::Velocity {
                dvl: DvlRecord::default(),
                covariance: [0.0; 9],
                status: 0,
            },
            WlReport::Transducer(Transducer {
                id: 0,
                velocity: 0.0,
                distance: None,
                rssi_dbm: 0.0,
                noise_dbm: 0.0,
            }),
            WlReport::Position(WlPosition {
                t_us: 0,
                ned: [0.0; 3],
                pos_std: 0.0,
                roll: 0.0,
                pitch: 0.0,
                yaw: 0.0,
                status: 0,
            }),
        ];
        for r in &reports {
            assert_eq!(wl_row(r).len(), cols(WL_HEADER));
        }
    }
}
