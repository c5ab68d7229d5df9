//! What an export's headers say: the values each voxel holds ([`Data`])
//! and their type ([`Element`]), and the exported block ([`Volume`]): its
//! size, where it lies in the box, and the physical size of a voxel
//! ([`Units`]), which scales every spacing and origin the headers write.

use crate::units::Units;

/// What each voxel of the export holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Data {
    /// `u8`: 1 solid, 0 void.
    Occupancy,
    /// Boolean (`u8` 0/1): 1 void (pore space), 0 solid — particles and
    /// fixed voxels alike; PoreSpy's convention (True = pore).
    Pores,
    /// `u32`: the id of the particle owning the voxel + 1, 0 void.
    Labels,
    /// `u8`: the species index (scene order) of the owner + 1, 0 void.
    Species,
}

impl Data {
    /// The name in file names and headers.
    pub fn name(self) -> &'static str {
        match self {
            Data::Occupancy => "occupancy",
            Data::Pores => "pores",
            Data::Labels => "labels",
            Data::Species => "species",
        }
    }

    /// The element type.
    pub fn element(self) -> Element {
        match self {
            Data::Occupancy | Data::Species => Element::U8,
            Data::Pores => Element::Bool,
            Data::Labels => Element::U32,
        }
    }

    /// Whether the values are re-drawn from the particle table (labels,
    /// species) rather than read off the box's bits.
    pub fn from_table(self) -> bool {
        matches!(self, Data::Labels | Data::Species)
    }

    /// What the values mean, for the headers' comments.
    pub fn meaning(self) -> &'static str {
        match self {
            Data::Occupancy => "1 = solid, 0 = void",
            Data::Pores => "1 (true) = void (pore space), 0 = solid",
            Data::Labels => "particle id + 1 (as in particles.csv), 0 = void",
            Data::Species => "species index + 1 (scene order), 0 = void",
        }
    }
}

/// The element type of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    U8,
    /// One byte, 0 or 1: NumPy's `bool`, `uint8` elsewhere.
    Bool,
    U32,
}

impl Element {
    pub fn bytes(self) -> u64 {
        match self {
            Element::U8 | Element::Bool => 1,
            Element::U32 => 4,
        }
    }
    pub fn nrrd_type(self) -> &'static str {
        match self {
            Element::U8 | Element::Bool => "uint8",
            Element::U32 => "uint32",
        }
    }
    pub fn met_type(self) -> &'static str {
        match self {
            Element::U8 | Element::Bool => "MET_UCHAR",
            Element::U32 => "MET_UINT",
        }
    }
    pub fn npy_descr(self) -> &'static str {
        match self {
            Element::U8 => "|u1",
            Element::Bool => "|b1",
            Element::U32 => "<u4",
        }
    }
    pub fn vtk_type(self) -> &'static str {
        match self {
            Element::U8 | Element::Bool => "unsigned_char",
            Element::U32 => "unsigned_int",
        }
    }
    /// The type name of VTK's XML formats.
    pub fn vtk_xml_type(self) -> &'static str {
        match self {
            Element::U8 | Element::Bool => "UInt8",
            Element::U32 => "UInt32",
        }
    }
}

/// What the headers say about the exported volume.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume {
    pub data: Data,
    pub element: Element,
    /// Samples along x, y, z.
    pub size: [u32; 3],
    /// The box voxel of sample (0, 0, 0).
    pub origin: [u32; 3],
    /// Where it came from, for comment lines.
    pub source: String,
    /// The size of a voxel.
    pub units: Units,
}

impl Volume {
    pub fn new(
        data: Data,
        size: [u32; 3],
        origin: [u32; 3],
        source: String,
        units: Units,
    ) -> Volume {
        Volume {
            data,
            element: data.element(),
            size,
            origin,
            source,
            units,
        }
    }

    /// Samples in the volume.
    pub fn voxels(&self) -> u64 {
        self.size.iter().map(|&n| n as u64).product()
    }

    /// The distance between neighbouring samples, in the unit.
    pub fn spacing(&self) -> f64 {
        self.units.voxel_size
    }

    /// The position of sample (0, 0, 0) as a point: the centre of its
    /// voxel, in the unit.
    pub fn origin_centre(&self) -> [f64; 3] {
        self.origin.map(|o| self.units.length(o as f64 + 0.5))
    }

    /// The low corner of sample (0, 0, 0) as a cell, in the unit.
    pub fn origin_corner(&self) -> [f64; 3] {
        self.origin.map(|o| self.units.length(o as f64))
    }

    /// Comment lines for the headers, without line breaks.
    pub fn comment_lines(&self) -> Vec<String> {
        let clean = |s: &str| {
            s.chars()
                .map(|c| if c.is_control() { ' ' } else { c })
                .collect::<String>()
        };
        let mut lines = vec![format!(
            "voxpack {}: {}; x fastest, then y, then z",
            self.data.name(),
            self.data.meaning()
        )];
        if !self.units.is_voxels() {
            lines.push(format!(
                "{}; positions and spacings in {}",
                self.units.describe(),
                self.units.unit
            ));
        }
        if !self.source.is_empty() {
            lines.push(clean(&self.source));
        }
        lines
    }
}
