//! The tag36h11 family: texture layout, tag-frame and tag-size conventions.
//!
//! **Tag size** is the edge of the **black square** (8 of the 10 cells), as in the AprilTag
//! libraries; the printed tag including its white quiet border is `10/8` of that.
//!
//! **Tag frame** (this project's convention, used everywhere outside the detector backends):
//! origin at the tag centre, **x to the right** and **y up** as seen when looking at the printed
//! tag upright, **z out of the tag face** towards the viewer. The AprilTag libraries report poses
//! in a frame with y down and z into the tag; [`crate::detect`] converts (a rotation of π about
//! x), so a tag lying on a box's top face with its frame equal to the face frame has z = the face
//! normal.
//!
//! **Corners** are listed counter-clockwise seen from the front: (−s/2, −s/2), (s/2, −s/2),
//! (s/2, s/2), (−s/2, s/2) — bottom-left, bottom-right, top-right, top-left of the upright tag.
//!
//! **Texture**: a 10 × 10 cell grid; the outer ring is white, the next ring black, and data bit
//! `i` (counted from the most significant of the 36) is white at column `bit_x[i] + 1`, row
//! `bit_y[i] + 1` (rows counted from the top), the layout of the C library's
//! `apriltag_to_image`. The code words and bit positions come from kornia-apriltag's tag36h11
//! table.

use crate::error::{PerceptionError, require_positive};
use crate::se3::Pose;
use nalgebra::Point3;

/// Number of cells across a tag36h11 texture, white border included.
pub const TOTAL_CELLS: usize = 10;
/// Number of cells across the black square (the span the tag size refers to).
pub const BLACK_CELLS: usize = 8;

/// The cells of one tag36h11 texture, `true` = white; `cells[row][column]`, row 0 at the top.
pub type TagCells = [[bool; TOTAL_CELLS]; TOTAL_CELLS];

/// The tag36h11 code book.
#[derive(Debug, Clone)]
pub struct Tag36h11 {
    codes: Vec<usize>,
    bit_x: Vec<i8>,
    bit_y: Vec<i8>,
}

impl Tag36h11 {
    /// Loads the family's code words and bit layout.
    pub fn new() -> Result<Self, PerceptionError> {
        let family = kornia_apriltag::family::TagFamily::tag36_h11()
            .map_err(|e| PerceptionError::Detector { backend: "kornia-apriltag", reason: e.to_string() })?;
        Ok(Self { codes: family.code_data, bit_x: family.bit_x, bit_y: family.bit_y })
    }

    /// Number of tags in the family (587).
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether the family is empty (never, for tag36h11).
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// The texture of tag `id`.
    pub fn cells(&self, id: u32) -> Result<TagCells, PerceptionError> {
        let code = *self
            .codes
            .get(id as usize)
            .ok_or(PerceptionError::UnknownTagId { id, count: self.codes.len() })?;
        let nbits = self.bit_x.len();
        let mut cells = [[false; TOTAL_CELLS]; TOTAL_CELLS];
        for (i, row) in cells.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = i == 0 || j == 0 || i == TOTAL_CELLS - 1 || j == TOTAL_CELLS - 1;
            }
        }
        for (i, (&bx, &by)) in self.bit_x.iter().zip(&self.bit_y).enumerate() {
            if (code >> (nbits - 1 - i)) & 1 == 1 {
                cells[by as usize + 1][bx as usize + 1] = true;
            }
        }
        Ok(cells)
    }
}

/// One physical tag: its id and size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagLayout {
    /// The tag36h11 id.
    pub id: u32,
    /// Edge of the black square (metres).
    pub size: f32,
}

impl TagLayout {
    /// A tag, rejecting a non-positive size (the id is checked against the family when the
    /// texture is built).
    pub fn new(id: u32, size: f32) -> Result<Self, PerceptionError> {
        Ok(Self { id, size: require_positive("tag size", size)? })
    }

    /// Edge of the whole printed texture, white border included (metres).
    pub fn total_size(&self) -> f32 {
        self.size * TOTAL_CELLS as f32 / BLACK_CELLS as f32
    }

    /// The four corners of the black square in the tag frame, counter-clockwise from the front.
    pub fn corners(&self) -> [Point3<f32>; 4] {
        let h = 0.5 * self.size;
        [Point3::new(-h, -h, 0.0), Point3::new(h, -h, 0.0), Point3::new(h, h, 0.0), Point3::new(-h, h, 0.0)]
    }

    /// The corners in another frame, given the tag's pose in it.
    pub fn corners_in(&self, tag_pose: &Pose) -> [Point3<f32>; 4] {
        self.corners().map(|c| tag_pose * c)
    }

    /// The texture cell (row, column) under a point `(x, y)` of the tag plane (tag frame), or
    /// `None` outside the printed texture.
    pub fn cell_at(&self, x: f32, y: f32) -> Option<(usize, usize)> {
        let cell = self.size / BLACK_CELLS as f32;
        let half = 0.5 * TOTAL_CELLS as f32;
        let col = (x / cell + half).floor();
        let row = (half - y / cell).floor();
        let range = 0.0..TOTAL_CELLS as f32;
        (range.contains(&col) && range.contains(&row)).then_some((row as usize, col as usize))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_have_the_two_border_rings_and_distinct_codes() {
        let family = Tag36h11::new().unwrap();
        assert_eq!(family.len(), 587);
        let a = family.cells(0).unwrap();
        let b = family.cells(1).unwrap();
        let ring = |r: usize| {
            (r..TOTAL_CELLS - r)
                .flat_map(move |k| [(r, k), (TOTAL_CELLS - 1 - r, k), (k, r), (k, TOTAL_CELLS - 1 - r)])
        };
        assert!(ring(0).all(|(i, j)| a[i][j]), "white outer ring");
        assert!(ring(1).all(|(i, j)| !a[i][j]), "black inner ring");
        assert_ne!(a, b);
        let white: usize = a.iter().flatten().filter(|&&c| c).count();
        // 36 outer cells white, plus between 1 and 35 white data bits.
        assert!(white > 36 && white < 72, "{white}");
        let err = family.cells(587).unwrap_err().to_string();
        assert!(err.contains("587"), "{err}");
    }

    #[test]
    fn cell_lookup_follows_the_tag_frame() {
        let tag = TagLayout::new(3, 0.16).unwrap();
        assert!((tag.total_size() - 0.2).abs() < 1e-6);
        // Top-left of the texture is (−0.1, +0.1); y up means row 0 is at the top.
        assert_eq!(tag.cell_at(-0.099, 0.099), Some((0, 0)));
        assert_eq!(tag.cell_at(0.099, -0.099), Some((9, 9)));
        assert_eq!(tag.cell_at(0.001, 0.001), Some((4, 5)));
        assert_eq!(tag.cell_at(0.11, 0.0), None);
        assert!(TagLayout::new(0, 0.0).is_err());
        let c = tag.corners();
        let n = (c[1] - c[0]).cross(&(c[3] - c[0]));
        assert!(n.z > 0.0, "counter-clockwise corners give the +z normal");
    }
}
