//! `bathyplan recon`: sidescan (+ DVL) logs → georeferenced depth points CSV, with a summary.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::config::Config;
use crate::fusion::logs;
use crate::geo::{LatLon, LocalFrame};
use crate::nav::DvlRecord;
use crate::points::write_points_csv;
use crate::sonar::Ping;
use crate::stream::{Decoder, DropCounts};

pub use crate::formats::{DvlFormat, SonarFormat};

/// `bathyplan recon`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sidescan log.
    #[arg(long, value_name = "FILE")]
    pub sonar: PathBuf,
    /// Sidescan format; by default from the file extension (.xtf, .81s).
    #[arg(long, value_enum)]
    pub sonar_format: Option<SonarFormat>,
    /// DVL log for dead reckoning and cross-track anchors (without it the navigation inside
    /// the sonar records is used).
    #[arg(long, value_name = "FILE", requires = "dvl_format")]
    pub dvl: Option<PathBuf>,
    /// DVL format.
    #[arg(long, value_enum, requires = "dvl")]
    pub dvl_format: Option<DvlFormat>,
    /// Survey origin of the local frame, `LAT,LON` in decimal degrees (default: the first
    /// ping's position).
    #[arg(long, value_name = "LAT,LON", value_parser = LatLon::parse)]
    pub origin: Option<LatLon>,
    /// Output points CSV (`x,y,depth,noise_var,t`).
    #[arg(long, value_name = "POINTS.csv")]
    pub out: PathBuf,
}

/// Records decoded from a file, what the decoder dropped, and whether reading stopped early.
struct Decoded<R> {
    records: Vec<R>,
    drops: DropCounts,
    read_error: Option<std::io::Error>,
}

/// Stream a file through a decoder in 64 KiB chunks; a read error keeps what came before.
fn decode_file<D: Decoder>(path: &Path, mut dec: D) -> anyhow::Result<Decoded<D::Record>> {
    let f = std::fs::File::open(path).with_context(|| format!("{}", path.display()))?;
    let mut records = Vec::new();
    let read_error = crate::stream::decode_stream(f, &mut dec, |r| {
        records.push(r);
        Ok(())
    })?;
    Ok(Decoded {
        records,
        drops: dec.drops().clone(),
        read_error,
    })
}

fn sonar_format_of(path: &Path, given: Option<SonarFormat>) -> anyhow::Result<SonarFormat> {
    if let Some(f) = given {
        return Ok(f);
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("xtf") => Ok(SonarFormat::Xtf),
        Some("81s") => Ok(SonarFormat::S81),
        _ => bail!(
            "{}: cannot tell the sonar format from the extension; pass --sonar-format xtf|81s",
            path.display()
        ),
    }
}

fn decode_sonar(path: &Path, fmt: SonarFormat) -> anyhow::Result<Decoded<Ping>> {
    decode_file(path, fmt.decoder())
}

/// Report what a decoder dropped and whether the file ended early; never fatal by itself.
fn report_input(
    kind: &str,
    path: &Path,
    n: usize,
    what: &str,
    drops: &DropCounts,
    err: &Option<std::io::Error>,
) {
    println!(
        "{kind}: {} — {n} {what} decoded; dropped: {drops}",
        path.display()
    );
    if let Some(e) = err {
        eprintln!(
            "warning: {}: read failed after {n} {what} ({e}); those are kept",
            path.display()
        );
    }
    let trunc = drops.events(crate::stream::DropReason::Truncated);
    if trunc > 0 {
        eprintln!(
            "warning: {}: the file ends inside a record (truncated); the {n} complete {what} before it are kept",
            path.display()
        );
    }
}

/// Run `bathyplan recon`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let rc = &cfg.recon_resolved();
    let fmt = sonar_format_of(&args.sonar, args.sonar_format)?;
    let sonar = decode_sonar(&args.sonar, fmt)?;
    report_input(
        "sonar",
        &args.sonar,
        sonar.records.len(),
        "pings",
        &sonar.drops,
        &sonar.read_error,
    );
    let mut pings = sonar.records;
    if pings.is_empty() {
        bail!(
            "{}: no sonar pings could be decoded (dropped: {}); is it really {}?",
            args.sonar.display(),
            sonar.drops,
            match fmt {
                SonarFormat::Xtf => "XTF",
                SonarFormat::S81 => "an Imagenex .81S file",
            }
        );
    }
    if logs::order_pings(&mut pings) {
        println!(
            "note: port samples are stored far-to-near in this file; reversed to nearest-first"
        );
    }
    let origin = match args.origin {
        Some(o) => o,
        None => {
            let first = logs::first_position(&pings)
                .with_context(|| format!("{}", args.sonar.display()))?;
            println!(
                "origin: {:.7},{:.7} (the first ping's position; pass --origin to fix it)",
                first.lat, first.lon
            );
            first
        }
    };
    let dvl = match (&args.dvl, args.dvl_format) {
        (Some(path), Some(dfmt)) => {
            let dvl = decode_dvl(path, dfmt)?;
            report_input(
                "dvl",
                path,
                dvl.records.len(),
                "records",
                &dvl.drops,
                &dvl.read_error,
            );
            let mut recs = dvl.records;
            logs::order_dvl(&pings, &mut recs)
                .with_context(|| format!("{} (dropped: {})", path.display(), dvl.drops))?;
            println!("nav: dead reckoning from the DVL, started at the first ping's position");
            // Each PD0 record carries its fixed leader's geometry, which the anchors use
            // before the config's: say which applies.
            if let Some(b) = recs.iter().find_map(|r| r.beams) {
                println!(
                    "dvl: beam angle {:.1}°, azimuths {:?}° (PD0 fixed leader; [recon] says {:.1}°)",
                    b.angle_deg, b.azimuth_deg, rc.dvl_beam_angle_deg
                );
            }
            Some(recs)
        }
        _ => {
            println!("nav: from the sonar records");
            None
        }
    };
    let out = logs::reconstruct(rc.clone(), LocalFrame::new(origin), pings, dvl);
    if let Some(ts) = out.track {
        println!(
            "dvl: {} velocities used; no velocity {}, unusable frame {}, gaps {}, out of order {}",
            ts.dvl_used, ts.no_velocity, ts.unusable_frame, ts.gaps, ts.out_of_order
        );
    }
    let points = out.points;
    write_points_csv(&args.out, &points)?;

    let st = out.recon;
    println!(
        "pings: {} in, {} used; dropped: no navigation {}, bad geometry {}, no altitude {}, nadir mismatch {}, no beam pattern {}",
        out.stream.pings_in,
        st.pings_used,
        out.stream.no_navigation,
        st.dropped_bad_geometry,
        st.dropped_no_altitude,
        st.dropped_nadir_mismatch,
        st.dropped_no_pattern
    );
    println!(
        "samples: water column {}, shadow {}, non-finite {}, beyond range {}; altitude from the sonar in {} pings; {} DVL anchors (gain calibrated on {} sides, not determined by the anchor on {}); {} anchors from earlier lines",
        st.samples_water_column,
        st.samples_shadow,
        st.samples_non_finite,
        st.samples_beyond_range,
        st.altitude_from_sonar,
        st.anchors_used,
        st.sides_gain_calibrated,
        st.sides_gain_undetermined,
        st.mapped_anchors
    );
    if points.is_empty() {
        println!("points: 0 written to {}", args.out.display());
    } else {
        let (lo, hi) = points.iter().fold((f64::MAX, f64::MIN), |(l, h), p| {
            (l.min(p.depth), h.max(p.depth))
        });
        let mut sd: Vec<f64> = points
            .iter()
            .filter_map(|p| p.noise_var)
            .map(f64::sqrt)
            .collect();
        sd.sort_by(f64::total_cmp);
        println!(
            "points: {} written to {}; depth {:.2} .. {:.2} m; noise std median {:.2} m, max {:.2} m",
            points.len(),
            args.out.display(),
            lo,
            hi,
            sd[sd.len() / 2],
            sd[sd.len() - 1]
        );
    }
    Ok(())
}

fn decode_dvl(path: &Path, fmt: DvlFormat) -> anyhow::Result<Decoded<DvlRecord>> {
    decode_file(path, fmt.decoder())
}
