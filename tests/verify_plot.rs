//! PNG line plots: a file is produced, decodes as a PNG of the documented size and is not blank.

use yadefoam::output::plot::{line_plot, PlotError, Series, SeriesStyle, PLOT_SIZE};
use yadefoam::verify::free_fall::{Damping, FreeFall, FreeFallParams};

#[test]
fn line_plot_writes_a_nontrivial_png() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("free_fall.png");
    let ff = FreeFall::new(FreeFallParams::table_2_1(
        2.0e5,
        Damping::Viscous { ratio: 0.3 },
    ))
    .unwrap();
    let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-3).collect();
    let z = ff.trajectory(&times);
    let line: Vec<(f64, f64)> = times.iter().copied().zip(z.iter().copied()).collect();
    let marks: Vec<(f64, f64)> = line.iter().step_by(50).copied().collect();
    line_plot(
        &path,
        "Sphere on a wall, viscous damping 0.3",
        "t (s)",
        "z (m)",
        &[
            Series {
                name: "closed form",
                points: &line,
                style: SeriesStyle::Line,
            },
            Series {
                name: "samples",
                points: &marks,
                style: SeriesStyle::Markers,
            },
        ],
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() > 10_000, "PNG only {} bytes", bytes.len());
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut img = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut img).unwrap();
    assert_eq!((info.width, info.height), PLOT_SIZE);
    let img = &img[..info.buffer_size()];
    // Not blank: a good share of non-white pixels (axes, text, curves) and several colours.
    let px: Vec<&[u8]> = img.chunks(3).collect();
    let non_white = px.iter().filter(|p| p.iter().any(|&c| c < 200)).count();
    assert!(non_white > 2000, "only {non_white} non-white pixels");
    let mut colours: Vec<[u8; 3]> = px.iter().map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 10, "{} colours", colours.len());
    if let Ok(dir) = std::env::var("YADEFOAM_PLOT_DIR") {
        std::fs::copy(&path, std::path::Path::new(&dir).join("free_fall.png")).unwrap();
    }
}

#[test]
fn empty_data_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let r = line_plot(
        &dir.path().join("x.png"),
        "t",
        "x",
        "y",
        &[Series {
            name: "nan",
            points: &[(f64::NAN, 1.0)],
            style: SeriesStyle::Line,
        }],
    );
    assert!(matches!(r, Err(PlotError::NoData)));
}
