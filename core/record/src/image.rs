//! Camera data: 8-bit grayscale images (`foxglove.RawImage`, encoding `mono8`), JPEG/PNG
//! images (`foxglove.CompressedImage`) and pinhole calibrations (`foxglove.CameraCalibration`).
//!
//! Image frames follow Foxglove's optical convention: origin at the optical centre, +x right in
//! the image, +y down, +z into the scene. Pixel rows are stored top row first.

use foxglove::messages::{CameraCalibration, CompressedImage, RawImage};

use crate::error::{Result, invalid};
use crate::time::Time;

/// Foxglove's encoding name for 8-bit grayscale pixels.
pub const MONO8: &str = "mono8";

/// An 8-bit grayscale image, row-major, top row first, no row padding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mono8Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width · height` brightness values.
    pub pixels: Vec<u8>,
}

impl Mono8Image {
    /// Checks that `pixels` holds exactly `width · height` values.
    pub fn new(width: u32, height: u32, pixels: Vec<u8>) -> Result<Self> {
        check_mono8_len(width, height, pixels.len(), "mono8 image pixels")?;
        Ok(Mono8Image { width, height, pixels })
    }

    /// Decodes a `foxglove.RawImage` holding `mono8` (or its alias `8UC1`) pixels, dropping any
    /// row padding (`step > width`).
    pub fn from_raw_image(image: &RawImage) -> Result<Self> {
        if image.encoding != MONO8 && image.encoding != "8UC1" {
            return Err(invalid(
                "raw image encoding",
                format!("got `{}`; expected `mono8` or `8UC1`", image.encoding),
            ));
        }
        let (width, height, step) = (image.width as usize, image.height as usize, image.step as usize);
        if step < width {
            return Err(invalid(
                "raw image step",
                format!("got {step} bytes per row for a width of {width} pixels; expected ≥ width"),
            ));
        }
        let needed = step.saturating_mul(height.saturating_sub(1)) + width;
        if height > 0 && image.data.len() < needed {
            return Err(invalid(
                "raw image data",
                format!(
                    "got {} bytes for {width}×{height} pixels with step {step}; expected ≥ {needed}",
                    image.data.len()
                ),
            ));
        }
        let pixels =
            (0..height).flat_map(|row| image.data[row * step..row * step + width].iter().copied()).collect();
        Ok(Mono8Image { width: image.width, height: image.height, pixels })
    }

    /// This image as a `foxglove.RawImage` in `frame_id`, stamped `time`.
    pub fn to_raw_image(&self, time: Time, frame_id: &str) -> RawImage {
        RawImage {
            timestamp: Some(time.to_foxglove()),
            frame_id: frame_id.to_owned(),
            width: self.width,
            height: self.height,
            encoding: MONO8.to_owned(),
            step: self.width,
            data: self.pixels.clone().into(),
        }
    }
}

/// Fails unless a mono8 buffer of `len` bytes covers `width × height` pixels exactly.
pub(crate) fn check_mono8_len(width: u32, height: u32, len: usize, field: &str) -> Result<()> {
    let expected = u64::from(width) * u64::from(height);
    if len as u64 != expected {
        return Err(invalid(
            field,
            format!("got {len} bytes; expected width × height = {width} × {height} = {expected}"),
        ));
    }
    Ok(())
}

/// The compression of a [`CompressedImage`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// JPEG (`FF D8 FF` signature).
    Jpeg,
    /// PNG (`89 50 4E 47 0D 0A 1A 0A` signature).
    Png,
}

impl ImageFormat {
    /// Foxglove's name for the format.
    pub fn name(self) -> &'static str {
        match self {
            ImageFormat::Jpeg => "jpeg",
            ImageFormat::Png => "png",
        }
    }

    fn signature(self) -> &'static [u8] {
        match self {
            ImageFormat::Jpeg => &[0xFF, 0xD8, 0xFF],
            ImageFormat::Png => &[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n'],
        }
    }

    /// Fails unless `data` starts with this format's file signature.
    pub(crate) fn check(self, data: &[u8], field: &str) -> Result<()> {
        if !data.starts_with(self.signature()) {
            let head: Vec<String> = data.iter().take(8).map(|b| format!("{b:02X}")).collect();
            return Err(invalid(
                field,
                format!(
                    "expected {} data starting with {:02X?}; got [{}] ({} bytes)",
                    self.name(),
                    self.signature(),
                    head.join(" "),
                    data.len()
                ),
            ));
        }
        Ok(())
    }

    /// The format a `foxglove.CompressedImage` declares (`jpeg`/`jpg`, `png`).
    pub fn of(image: &CompressedImage) -> Result<Self> {
        match image.format.to_ascii_lowercase().as_str() {
            "jpeg" | "jpg" => Ok(ImageFormat::Jpeg),
            "png" => Ok(ImageFormat::Png),
            other => {
                Err(invalid("compressed image format", format!("got `{other}`; expected `jpeg` or `png`")))
            }
        }
    }
}

/// Pinhole intrinsics without distortion, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PinholeIntrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl PinholeIntrinsics {
    /// The Foxglove calibration message (`plumb_bob` model with zero distortion, identity
    /// rectification, P = [K | 0]).
    pub fn to_calibration(&self, time: Time, frame_id: &str) -> Result<CameraCalibration> {
        let values = [("fx", self.fx), ("fy", self.fy), ("cx", self.cx), ("cy", self.cy)];
        for (name, value) in values {
            let positive_needed = name.starts_with('f');
            if !value.is_finite() || (positive_needed && value <= 0.0) {
                return Err(invalid(
                    format!("camera intrinsics {name}"),
                    format!(
                        "got {value}; expected a finite{} number of pixels",
                        if positive_needed { ", positive" } else { "" }
                    ),
                ));
            }
        }
        let (fx, fy, cx, cy) = (self.fx, self.fy, self.cx, self.cy);
        Ok(CameraCalibration {
            timestamp: Some(time.to_foxglove()),
            frame_id: frame_id.to_owned(),
            width: self.width,
            height: self.height,
            distortion_model: "plumb_bob".to_owned(),
            d: vec![0.0; 5],
            k: vec![fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: vec![fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        })
    }

    /// Reads the intrinsics back from a calibration's K matrix.
    pub fn from_calibration(calibration: &CameraCalibration) -> Result<Self> {
        if calibration.k.len() != 9 {
            return Err(invalid(
                "camera calibration K",
                format!("got {} values; expected a 3×3 row-major matrix (9 values)", calibration.k.len()),
            ));
        }
        let k = &calibration.k;
        Ok(PinholeIntrinsics {
            width: calibration.width,
            height: calibration.height,
            fx: k[0],
            fy: k[4],
            cx: k[2],
            cy: k[5],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_rows_are_stripped_on_decode() {
        let raw = RawImage {
            width: 2,
            height: 2,
            step: 3,
            encoding: "mono8".into(),
            data: vec![1, 2, 99, 3, 4].into(),
            ..RawImage::default()
        };
        let image = Mono8Image::from_raw_image(&raw).expect("valid padded image");
        assert_eq!(image.pixels, vec![1, 2, 3, 4]);
        let short = RawImage { data: vec![1, 2, 99, 3].into(), ..raw.clone() };
        assert!(Mono8Image::from_raw_image(&short).is_err());
        let rgb = RawImage { encoding: "rgb8".into(), ..raw };
        let err = Mono8Image::from_raw_image(&rgb).expect_err("rgb8 is not mono8");
        assert!(err.to_string().contains("rgb8"), "{err}");
    }

    #[test]
    fn wrong_pixel_count_names_the_expected_size() {
        let err = Mono8Image::new(4, 3, vec![0; 11]).expect_err("11 ≠ 12");
        assert!(err.to_string().contains("4 × 3 = 12"), "{err}");
    }

    #[test]
    fn signatures_are_checked() {
        assert!(ImageFormat::Jpeg.check(&[0xFF, 0xD8, 0xFF, 0xE0], "jpeg").is_ok());
        assert!(ImageFormat::Png.check(&[0xFF, 0xD8, 0xFF, 0xE0], "png").is_err());
        assert!(ImageFormat::Jpeg.check(&[], "jpeg").is_err());
    }

    #[test]
    fn calibration_round_trips_and_rejects_bad_focal_length() {
        let intr = PinholeIntrinsics { width: 640, height: 480, fx: 303.5, fy: 304.0, cx: 320.5, cy: 239.5 };
        let cal = intr.to_calibration(Time::ZERO, "d455_optical").expect("valid");
        assert_eq!(cal.p[0], 303.5);
        assert_eq!(cal.p[6], 239.5);
        assert_eq!(PinholeIntrinsics::from_calibration(&cal).ok(), Some(intr));
        let bad = PinholeIntrinsics { fx: 0.0, ..intr };
        assert!(bad.to_calibration(Time::ZERO, "cam").is_err());
    }
}
