//! NumPy `.npy` (format version 1.0), written without NumPy: the magic
//! `\x93NUMPY`, the version bytes 1, 0, the header length (`u16`,
//! little-endian), then the header, a Python dict literal
//! `{'descr': '|u1', 'fortran_order': False, 'shape': (nz, ny, nx), }`
//! padded with spaces and ended by `\n` so that the data starts at a
//! multiple of 64 bytes, then the data. The data is the raw volume
//! unchanged (x fastest) in either [`Order`]: C order with the shape
//! (nz, ny, nx), so `a[z, y, x]` is voxel (x, y, z) of the region, or
//! Fortran order with the shape (nx, ny, nz), so `a[x, y, z]` is: the same
//! bytes, no copy either way.

use super::Volume;

/// The magic string that starts every `.npy` file.
pub const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// How the array indexes the volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// C order, shape (nz, ny, nx): `a[z, y, x]`.
    ZyxC,
    /// Fortran order, shape (nx, ny, nz): `a[x, y, z]`.
    XyzFortran,
}

/// The header (magic through the final `\n`) of the volume `v`.
pub fn header(v: &Volume, order: Order) -> Vec<u8> {
    let [nx, ny, nz] = v.size;
    let (fortran, shape) = match order {
        Order::ZyxC => ("False", format!("({nz}, {ny}, {nx})")),
        Order::XyzFortran => ("True", format!("({nx}, {ny}, {nz})")),
    };
    let dict = format!(
        "{{'descr': '{}', 'fortran_order': {fortran}, 'shape': {shape}, }}",
        v.element.npy_descr()
    );
    // 6 magic + 2 version + 2 length + dict + padding + '\n'.
    let unpadded = 10 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let len = dict.len() + pad + 1;
    let mut out = Vec::with_capacity(10 + len);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    // Three dimensions never need more than a u16 of header.
    out.extend_from_slice(&(len as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    out
}

#[cfg(test)]
mod tests {
    use super::super::{Data, Volume};
    use super::*;
    use crate::units::Units;

    #[test]
    fn header_is_aligned_and_names_type_order_and_shape() {
        for (data, descr) in [
            (Data::Occupancy, "|u1"),
            (Data::Labels, "<u4"),
            (Data::Pores, "|b1"),
        ] {
            let v = Volume::new(data, [70, 5, 300], [0; 3], String::new(), Units::default());
            for (order, fortran, shape) in [
                (Order::ZyxC, "False", "(300, 5, 70)"),
                (Order::XyzFortran, "True", "(70, 5, 300)"),
            ] {
                let h = header(&v, order);
                assert_eq!(h.len() % 64, 0);
                assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
                let len = u16::from_le_bytes([h[8], h[9]]) as usize;
                assert_eq!(10 + len, h.len());
                let text = std::str::from_utf8(&h[10..]).unwrap();
                assert!(text.ends_with('\n'));
                assert!(text.starts_with(&format!(
                    "{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape}, }}"
                )));
            }
        }
    }
}
