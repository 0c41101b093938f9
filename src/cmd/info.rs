//! `bravais info`: describes a volume file (lattice, dims, voxel type, geometry, value range).

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::CmdResult;
use super::args::ReadArgs;
use crate::volume::io;

/// `bravais info`: the file and how to read it.
#[derive(Args)]
pub struct InfoArgs {
    /// Volume file.
    pub file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Loads the file and prints its description. A DICOM folder's series are listed too; with
/// several and no `--series`, only the list is printed.
pub fn run(a: InfoArgs) -> CmdResult<()> {
    let series = match io::Format::from_path(&a.file) {
        Some(io::Format::Dicom) if a.read.dims.is_none() => io::dicom::list_series(&a.file)?,
        _ => Vec::new(),
    };
    let listed: Vec<_> = series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            json!({"index": i, "uid": s.uid, "modality": s.modality,
                   "description": s.description, "files": s.files, "dims": s.dims})
        })
        .collect();
    let print_series = || {
        for (i, s) in series.iter().enumerate() {
            println!(
                "  series [{i}] {} {} '{}': {} files, {} x {} x {}",
                s.uid, s.modality, s.description, s.files, s.dims[0], s.dims[1], s.dims[2]
            );
        }
    };
    if series.len() > 1 && a.read.series.is_none() {
        if a.json {
            println!("{}", json!({"file": a.file, "series": listed}));
        } else {
            println!(
                "{}: {} DICOM series; open one with --series INDEX or --series UID",
                a.file.display(),
                series.len()
            );
            print_series();
        }
        return Ok(());
    }
    let vol = io::load(&a.file, &a.read.load_options()?)?;
    let (lo, hi) = vol.data_range();
    if a.json {
        let v = json!({
            "file": a.file,
            "lattice": vol.lattice(),
            "dims": vol.dims(),
            "cosets": vol.lattice().cosets(),
            "voxel_type": vol.voxel_type(),
            "spacing": vol.spacing(),
            "origin": vol.origin(),
            "axes": vol.frame(),
            "min": lo,
            "max": hi,
            "bytes": vol.source_bytes(),
            "stored_bytes": vol.storage_bytes(),
            "samples": vol.sample_count(),
            "no_data": vol.no_data(),
            "frames": vol.frames().count,
            "frame": vol.frames().index,
            "series": listed,
        });
        println!("{v}");
        return Ok(());
    }
    let d = vol.dims();
    let s = vol.spacing();
    let o = vol.origin();
    let cosets = vol.lattice().cosets();
    println!("{}", a.file.display());
    println!(
        "  lattice     {} ({} coset{})",
        vol.lattice(),
        cosets,
        if cosets > 1 { "s" } else { "" }
    );
    println!(
        "  dims        {} x {} x {}{}",
        d[0],
        d[1],
        d[2],
        if cosets > 1 { " per coset" } else { "" }
    );
    println!("  voxel type  {}", vol.voxel_type());
    println!("  spacing     {} {} {}", s[0], s[1], s[2]);
    println!("  origin      {} {} {}", o[0], o[1], o[2]);
    let f = vol.frame();
    if !crate::volume::frame::is_identity(&f) {
        let v = |a: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", a[0], a[1], a[2]);
        println!("  axes        x {}  y {}  z {}", v(f[0]), v(f[1]), v(f[2]));
    }
    let fr = vol.frames();
    if fr.count > 1 {
        println!(
            "  frames      {} (0 to {}; this is frame {}, --frame N reads another)",
            fr.count,
            fr.count - 1,
            fr.index
        );
    }
    println!("  value range {lo} .. {hi}");
    if vol.no_data() > 0 {
        println!(
            "  no data     {} samples (NaN or infinite; transparent, never a surface)",
            vol.no_data()
        );
    }
    println!(
        "  bytes       {} ({} in memory)",
        vol.source_bytes(),
        vol.storage_bytes()
    );
    print_series();
    Ok(())
}
