//! PNG pictures: the embedded plot font registered, the picture drawn into a temporary `.png`
//! next to the destination and renamed onto it.

use crate::WriteError;
use crate::atomic::folder_of;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// DejaVu Sans (permissive licence, `assets/fonts/` in the repository), embedded once for every
/// PNG plot the project draws, so pictures render on machines without system fonts.
static PLOT_FONT_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The drawing area [`write_png`] hands to its drawing function (white, with the font
/// registered as `"sans-serif"`).
pub type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// What a drawing function may fail with: any error (plotters' own convert with `?`).
pub type DrawError = Box<dyn std::error::Error + Send + Sync>;

/// Draws a `size` (width, height) picture with `draw` and writes it to `path` atomically.
pub fn write_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas<'_>) -> Result<(), DrawError>,
) -> Result<(), WriteError> {
    // Registering again (several pictures in one process) is harmless: the last one wins.
    plotters::style::register_font("sans-serif", FontStyle::Normal, PLOT_FONT_TTF)
        .map_err(|_| WriteError::new(path, "the embedded font could not be registered"))?;
    // The image encoder picks the format from the extension, so the temporary file ends in .png.
    let dir = folder_of(path);
    let tmp = tempfile::Builder::new()
        .suffix(".png")
        .tempfile_in(dir)
        .map_err(|e| WriteError::new(path, format!("no temporary file in {}: {e}", dir.display())))?;
    {
        let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| WriteError::new(path, e))?;
        draw(&root).map_err(|e| WriteError::new(path, e))?;
        root.present().map_err(|e| WriteError::new(path, e))?;
    }
    tmp.persist(path).map_err(|e| WriteError::new(path, e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_is_written_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        write_png(&path, (64, 48), |root| {
            root.draw(&Circle::new((32, 24), 10, RED.filled()))?;
            root.draw(&Text::new("x", (2, 2), ("sans-serif", 12)))?;
            Ok(())
        })
        .unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
        // A drawing that fails leaves neither the destination nor a temporary file.
        let bad = dir.path().join("bad.png");
        let err = write_png(&bad, (64, 48), |_| Err("no data to plot".into())).unwrap_err();
        assert!(err.to_string().contains("bad.png") && err.to_string().contains("no data"), "{err}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("p.png")]);
    }
}
