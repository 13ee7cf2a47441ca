//! Tests of `dynamics::plot`: both formats are written (atomically, leaving
//! no temporary files), the SVG carries the texts, the PNG is a PNG, and
//! awkward data (log of zero, NaN, empty series) does not fail.

use dynamics::plot::{Figure, PlotKind, Series, write_png, write_svg};
use std::path::Path;

fn line_figure(log_y: bool) -> Figure {
    let decay = (0..=200)
        .map(|i| {
            let t = i as f64 * 0.05;
            (t, (-0.5 * t).exp() * (3.0 * t).cos().abs())
        })
        .collect();
    let energy = (0..=200).map(|i| (i as f64 * 0.05, 0.5)).collect();
    Figure {
        title: "Plate modes: amplitude decay".into(),
        x_label: "time t [s]".into(),
        y_label: "amplitude |q1|".into(),
        log_y,
        kind: PlotKind::Line,
        series: vec![
            Series {
                label: "mode (1,1)".into(),
                points: decay,
            },
            Series {
                label: "energy".into(),
                points: energy,
            },
        ],
    }
}

fn eigen_figure() -> Figure {
    let pts = |re: f64| {
        (1..=6)
            .map(|k| (re * k as f64, 10.0 * k as f64))
            .collect::<Vec<_>>()
    };
    Figure {
        title: "Eigenvalues of the linearisation".into(),
        x_label: "Re λ".into(),
        y_label: "Im λ".into(),
        log_y: false,
        kind: PlotKind::Scatter,
        series: vec![
            Series {
                label: "stable".into(),
                points: pts(-0.3),
            },
            Series {
                label: "unstable".into(),
                points: pts(0.1),
            },
        ],
    }
}

fn only_file(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn writes_svg_with_labels_and_legend() {
    let dir = tempfile::tempdir().unwrap();
    for (name, fig) in [
        ("lin.svg", line_figure(false)),
        ("log.svg", line_figure(true)),
        ("eig.svg", eigen_figure()),
    ] {
        let path = dir.path().join(name);
        write_svg(&fig, &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{name}");
        for text in [&fig.title, &fig.x_label, &fig.y_label]
            .into_iter()
            .chain(fig.series.iter().map(|s| &s.label))
        {
            assert!(svg.contains(text.as_str()), "{name}: missing {text:?}");
        }
    }
    assert_eq!(only_file(dir.path()), ["eig.svg", "lin.svg", "log.svg"]);
}

#[test]
fn writes_png() {
    let dir = tempfile::tempdir().unwrap();
    for (name, fig) in [
        ("lin.png", line_figure(false)),
        ("log.png", line_figure(true)),
        ("eig.png", eigen_figure()),
    ] {
        let path = dir.path().join(name);
        write_png(&fig, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.len() > 10_000, "{name}: only {} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        // IHDR: width and height.
        assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 1000);
        assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 600);
    }
    assert_eq!(only_file(dir.path()), ["eig.png", "lin.png", "log.png"]);
    // Set DYNAMICS_PLOT_DIR to keep copies for looking at them.
    if let Ok(keep) = std::env::var("DYNAMICS_PLOT_DIR") {
        for name in ["lin.png", "log.png", "eig.png"] {
            std::fs::copy(dir.path().join(name), Path::new(&keep).join(name)).unwrap();
        }
    }
}

#[test]
fn overwrites_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.svg");
    std::fs::write(&path, "old").unwrap();
    write_svg(&line_figure(false), &path).unwrap();
    assert!(std::fs::read_to_string(&path).unwrap().starts_with("<svg"));
    assert_eq!(only_file(dir.path()), ["plot.svg"]);
}

#[test]
fn awkward_data_is_tolerated() {
    let dir = tempfile::tempdir().unwrap();
    let fig = Figure {
        title: "awkward".into(),
        log_y: true,
        series: vec![
            Series {
                label: "zeros and NaN".into(),
                points: vec![
                    (0.0, 1.0),
                    (1.0, 0.0),
                    (2.0, f64::NAN),
                    (3.0, 1e-3),
                    (4.0, -1.0),
                    (5.0, 1e2),
                ],
            },
            Series {
                label: "all zero".into(),
                points: vec![(0.0, 0.0), (1.0, 0.0)],
            },
            Series::default(),
        ],
        ..Figure::default()
    };
    write_svg(&fig, &dir.path().join("a.svg")).unwrap();
    write_png(&fig, &dir.path().join("a.png")).unwrap();
    // Nothing drawable at all, linear and log.
    for log_y in [false, true] {
        let empty = Figure {
            log_y,
            ..Figure::default()
        };
        write_svg(&empty, &dir.path().join("e.svg")).unwrap();
        write_png(&empty, &dir.path().join("e.png")).unwrap();
    }
    // A constant series.
    let flat = Figure {
        series: vec![Series {
            label: "flat".into(),
            points: vec![(1.0, 2.0), (1.0, 2.0)],
        }],
        ..Figure::default()
    };
    write_png(&flat, &dir.path().join("f.png")).unwrap();
}

#[test]
fn missing_directory_is_an_io_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/plot.png");
    let err = write_png(&line_figure(false), &path).unwrap_err();
    assert!(err.to_string().contains("plot.png"), "{err}");
    let err = write_svg(&line_figure(false), &dir.path().join("no/plot.svg")).unwrap_err();
    assert!(
        matches!(err, dynamics::plot::PlotError::Io { .. }),
        "{err:?}"
    );
}
