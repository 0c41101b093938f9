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
    let opts = a.read.load_options()?;
    let vol = io::load(&a.file, &opts)?;
    let (lo, hi) = vol.data_range();
    // What a render without a scene would choose (raw values).
    let look = crate::scene::FirstLook::of(&vol).map(|f| {
        [f.iso, f.top].map(|x| {
            let raw = crate::scene::first_look::shortest_raw(&vol, x);
            raw.parse::<f64>().unwrap_or_else(|_| vol.to_raw(x as f64))
        })
    });
    // What each filter that reads spline coefficients would hold besides the samples: one
    // f32 per sample, solved when a render uses the filter. `info` does not solve them (on a
    // 512x512x186 CT that took 1.4 s of its 2.4 s); `bravais profile --filter F` times it.
    let holds = vol.coefficients_of();
    let coefficients: Vec<(crate::recon::FilterKind, crate::recon::prefilter::Prefilter)> =
        crate::recon::FilterKind::on_lattice(vol.lattice())
            .filter(|_| holds.is_none())
            .filter_map(|f| f.def().prefilter.map(|p| (f, p)))
            .collect();
    let coefficient_bytes = vol.sample_count() * std::mem::size_of::<f32>();
    let zarr = (opts.read.raw.is_none()
        && io::Format::from_path(&a.file) == Some(io::Format::Zarr))
    .then(|| zarr_info(&a.file, &opts.read))
    .transpose()?;
    if a.json {
        let mut v = json!({
            "file": a.file,
            "lattice": vol.lattice(),
            "dims": vol.dims(),
            "cosets": vol.lattice().cosets(),
            "voxel_type": vol.voxel_type(),
            "spacing": vol.spacing(),
            "origin": vol.origin(),
            "axes": vol.frame(),
            "space": vol.space().name(),
            "frame": vol.space().describe(),
            "axis_codes": vol.space().is_patient().then(|| crate::volume::frame::axis_codes(&vol.frame())),
            "min": lo,
            "max": hi,
            "bytes": vol.source_bytes(),
            "stored_bytes": vol.storage_bytes(),
            "samples": vol.sample_count(),
            "no_data": vol.no_data(),
            "frames": vol.frames().count,
            "frame": vol.frames().index,
            "frame_axis": vol.frames().axis,
            "series": listed,
            "first_look": look.map(|[iso, top]| json!({"iso": iso, "top": top})),
            "coefficients": coefficients.iter().map(|(f, p)| json!({
                "filter": f.name(), "method": p.describe(), "bytes": coefficient_bytes,
            })).collect::<Vec<_>>(),
            "notes": vol.notes(),
            "units": vol.units(),
            "windows": vol.windows().iter().map(|w| {
                let (black, white) = w.range();
                json!({"center": w.center, "width": w.width, "explanation": w.explanation,
                       "function": w.function, "black": black, "white": white})
            }).collect::<Vec<_>>(),
            "coefficients_of": holds,
        });
        if let Some((z, _)) = zarr {
            v["zarr"] = z;
        }
        println!("{v}");
        return Ok(());
    }
    let d = vol.dims();
    let s = vol.spacing();
    let o = vol.origin();
    let cosets = vol.lattice().cosets();
    println!("{}", crate::message::line(&a.file.display().to_string()));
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
    let space = vol.space();
    println!("  frame       {}", space.describe());
    if space.is_patient() {
        // nibabel's axis codes: the direction each volume axis points toward
        println!(
            "  axis codes  {} (x, y, z toward; patient RAS+ world)",
            crate::volume::frame::axis_codes(&f)
        );
    }
    if !crate::volume::frame::is_identity(&f) {
        let v = |a: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", a[0], a[1], a[2]);
        println!("  axes        x {}  y {}  z {}", v(f[0]), v(f[1]), v(f[2]));
    }
    let fr = vol.frames();
    if fr.count > 1 {
        println!(
            "  {:<11} {} (0 to {}; this is {} {}, --frame N reads another)",
            fr.axis.many(),
            fr.count,
            fr.count - 1,
            fr.axis.one(),
            fr.index
        );
    }
    match vol.units() {
        Some(u) if !u.is_empty() => println!("  value range {lo} .. {hi} {u}"),
        _ => println!("  value range {lo} .. {hi}"),
    }
    // The file's display windows: the first is a slice's first look, `w` in the viewer
    // cycles them.
    let unit = vol.units().unwrap_or("");
    for (i, w) in vol.windows().iter().enumerate() {
        println!(
            "  window {:<4} {}: {}{}",
            i + 1,
            w.name(i),
            w.describe(unit),
            if i == 0 {
                "; a slice's first look (the viewer's w key cycles the windows)"
            } else {
                ""
            }
        );
    }
    if let Some([iso, top]) = look {
        let short = |x: f64| {
            let s = format!("{x:.4}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        };
        println!(
            "  first look  iso {} (Otsu's threshold), top {} (99.5th percentile above it)",
            short(iso),
            short(top)
        );
    }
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
    if let Some(spline) = holds {
        println!(
            "  holds       {spline} coefficients, not samples (bravais convert --prefilter; samples' range {} .. {}); only --filter {spline} renders it",
            vol.to_raw(0.0),
            vol.to_raw(1.0)
        );
    }
    for (f, p) in &coefficients {
        println!(
            "  coefficients {}: {coefficient_bytes} bytes when a render uses it, solved then ({}; bravais profile times it)",
            f.name(),
            p.describe()
        );
    }
    for n in vol.notes() {
        println!("  note        {}", crate::message::line(n));
    }
    print_series();
    if let Some((_, text)) = zarr {
        print!("{text}");
    }
    Ok(())
}

/// The Zarr store's pyramid, axes, type, chunking and codecs, as JSON and as the text lines of
/// `info`, with the level the readers chose under `opts`.
fn zarr_info(
    file: &std::path::Path,
    opts: &io::ReadOptions,
) -> CmdResult<(serde_json::Value, String)> {
    let p = io::zarr::open(file)?;
    let (chosen, _) = p.choose(opts)?;
    let axes: Vec<String> = p
        .axes
        .iter()
        .map(|x| match &x.unit {
            Some(u) => format!("{} ({}, {u})", x.name, x.kind),
            None if x.kind.is_empty() => x.name.clone(),
            None => format!("{} ({})", x.name, x.kind),
        })
        .collect();
    let l0 = &p.levels[chosen];
    let join = |v: &[u64]| v.iter().map(u64::to_string).collect::<Vec<_>>().join("×");
    let mut t = String::new();
    use std::fmt::Write;
    let _ = writeln!(
        t,
        "  zarr        v{}{}, {}, chunks {} (array order), codecs {}",
        l0.zarr_format,
        p.ome
            .as_ref()
            .map(|v| format!(", OME-NGFF {v}"))
            .unwrap_or_default(),
        l0.elem.name(),
        join(&l0.chunks),
        l0.codecs
    );
    let _ = writeln!(t, "  axes        {}", axes.join(", "));
    if let Some((a, n)) = p.frame_axis {
        let _ = writeln!(t, "  frame axis  '{}' ({n} frames)", p.axes[a].name);
    }
    let mut levels = Vec::new();
    for (i, l) in p.levels.iter().enumerate() {
        let s = l.spacing();
        let _ = writeln!(
            t,
            "  level {i}{}   {} (shape {}), spacing {} {} {}, {} bytes per frame",
            if i == chosen { "*" } else { " " },
            join(&l.dims()),
            join(&l.shape),
            s[0],
            s[1],
            s[2],
            l.frame_bytes()
        );
        levels.push(json!({
            "path": l.path, "shape": l.shape, "dims": l.dims(), "chunks": l.chunks,
            "spacing": s, "origin": l.origin(), "bytes": l.frame_bytes(),
            "zarr_format": l.zarr_format, "codecs": l.codecs,
        }));
    }
    let _ = writeln!(t, "  (* the level read; --level N picks another)");
    let v = json!({
        "ome": p.ome,
        "axes": p.axes.iter().map(|x| json!({"name": x.name, "type": x.kind, "unit": x.unit})).collect::<Vec<_>>(),
        "voxel_type": l0.elem.name(),
        "frames": p.frame_axis.map_or(1, |f| f.1),
        "levels": levels,
        "level": chosen,
    });
    Ok((v, t))
}
