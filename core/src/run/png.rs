//! Writing a picture: the embedded plot font registered, the picture drawn into a temporary
//! PNG next to the destination and renamed onto it, so a failed or interrupted plot never
//! leaves a half-written file under the final name.

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The drawing area [`write_png`] hands to its drawing function.
pub type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws a `size` (width, height) picture with `draw` and writes it to `path`.
pub fn write_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas<'_>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, physhsi_assets::PLOT_FONT_TTF)
        .map_err(|_| anyhow::anyhow!("the embedded font could not be registered"))?;
    // The image encoder picks the format from the extension, so the temporary file ends in .png.
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
        draw(&root)?;
        root.present().map_err(|e| anyhow::anyhow!("cannot write {}: {e}", tmp.display()))?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}
