//! Box-aligned regions of voxels, `[lo, hi)` on each axis, and their
//! command-line form `X0:X1,Y0:Y1,Z0:Z1`, where a part may leave out
//! either bound (`:`, `10:`, `:80`, or nothing) to keep a default.

use crate::error::{Error, Result};
use crate::grid::Dims;
use serde::Serialize;

/// A box-aligned block of voxels: half-open ranges `[lo, hi)` per axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Region {
    pub x: [u32; 2],
    pub y: [u32; 2],
    pub z: [u32; 2],
}

impl Region {
    /// The whole box.
    pub fn whole(d: Dims) -> Region {
        Region {
            x: [0, d.nx],
            y: [0, d.ny],
            z: [0, d.nz],
        }
    }

    /// The range of axis `a` (0 = x, 1 = y, 2 = z).
    pub fn axis(&self, a: usize) -> [u32; 2] {
        [self.x, self.y, self.z][a]
    }

    /// Voxels along each axis.
    pub fn size(&self) -> [u32; 3] {
        [0, 1, 2].map(|a| {
            let r = self.axis(a);
            r[1].saturating_sub(r[0])
        })
    }

    /// Voxels in the region.
    pub fn voxels(&self) -> u64 {
        self.size().iter().map(|&n| n as u64).product()
    }

    /// Whether the region holds no voxel.
    pub fn is_empty(&self) -> bool {
        self.voxels() == 0
    }

    /// Whether voxel (x, y, z) lies inside.
    pub fn contains(&self, x: u32, y: u32, z: u32) -> bool {
        (self.x[0]..self.x[1]).contains(&x)
            && (self.y[0]..self.y[1]).contains(&y)
            && (self.z[0]..self.z[1]).contains(&z)
    }

    /// `x0:x1,y0:y1,z0:z1`, the form [`RegionSpec::parse`] reads.
    pub fn text(&self) -> String {
        format!(
            "{}:{},{}:{},{}:{}",
            self.x[0], self.x[1], self.y[0], self.y[1], self.z[0], self.z[1]
        )
    }
}

/// A region as given on the command line: per axis, each bound or `None`
/// for the default.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RegionSpec {
    pub bounds: [[Option<u32>; 2]; 3],
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl RegionSpec {
    /// Parses `X0:X1,Y0:Y1,Z0:Z1`; `flag` names the option in errors.
    pub fn parse(flag: &str, text: &str) -> Result<RegionSpec> {
        let bad = |why: String| {
            Error::option(
                flag,
                format!(
                    "`{text}`: {why}; write X0:X1,Y0:Y1,Z0:Z1 in voxels, e.g. 0:100,0:100,20:80 (a bound left out keeps its default, e.g. :,:,20:80)"
                ),
            )
        };
        let parts: Vec<&str> = text.split(',').collect();
        if parts.len() != 3 {
            return Err(bad(format!(
                "{} part(s), but it needs three (x, y, z)",
                parts.len()
            )));
        }
        let mut spec = RegionSpec::default();
        for (a, part) in parts.iter().enumerate() {
            let part = part.trim();
            if part.is_empty() {
                continue;
            }
            let Some((lo, hi)) = part.split_once(':') else {
                return Err(bad(format!(
                    "{} part `{part}` has no `:` between its bounds",
                    AXES[a]
                )));
            };
            for (k, v) in [lo.trim(), hi.trim()].into_iter().enumerate() {
                if v.is_empty() {
                    continue;
                }
                spec.bounds[a][k] = Some(v.parse::<u32>().map_err(|_| {
                    bad(format!(
                        "{} bound `{v}` is not a whole number of voxels",
                        AXES[a]
                    ))
                })?);
            }
        }
        Ok(spec)
    }

    /// Whether axis `a` has a bound given.
    pub fn given(&self, a: usize) -> bool {
        self.bounds[a].iter().any(Option::is_some)
    }

    /// The region: the given bounds, the rest from `default`, checked to
    /// lie inside the box `d` and hold at least one voxel per axis.
    pub fn resolve(&self, flag: &str, d: Dims, default: Region) -> Result<Region> {
        let n = [d.nx, d.ny, d.nz];
        let mut r = default;
        for a in 0..3 {
            let def = default.axis(a);
            let lo = self.bounds[a][0].unwrap_or(def[0]);
            let hi = self.bounds[a][1].unwrap_or(def[1]);
            if hi > n[a] {
                return Err(Error::option(
                    flag,
                    format!(
                        "{} range {lo}:{hi} ends past the box (n{} = {}; ranges are half-open, lo:hi with hi <= n{})",
                        AXES[a], AXES[a], n[a], AXES[a]
                    ),
                ));
            }
            if lo >= hi {
                return Err(Error::option(
                    flag,
                    format!("{} range {lo}:{hi} is empty (it needs lo < hi)", AXES[a]),
                ));
            }
            match a {
                0 => r.x = [lo, hi],
                1 => r.y = [lo, hi],
                _ => r.z = [lo, hi],
            }
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_full_partial_and_default_bounds() {
        let d = Dims::new(100, 80, 60, true, true);
        let whole = Region::whole(d);
        let r = RegionSpec::parse("--region", "10:20,0:80,5:6")
            .unwrap()
            .resolve("--region", d, whole)
            .unwrap();
        assert_eq!((r.x, r.y, r.z), ([10, 20], [0, 80], [5, 6]));
        assert_eq!(r.voxels(), 10 * 80);
        assert_eq!(r.text(), "10:20,0:80,5:6");
        let s = RegionSpec::parse("--region", ":, 30: ,:40").unwrap();
        assert!(!s.given(0) && s.given(1) && s.given(2));
        let r = s.resolve("--region", d, whole).unwrap();
        assert_eq!((r.x, r.y, r.z), ([0, 100], [30, 80], [0, 40]));
        assert_eq!(
            RegionSpec::parse("--region", ",,").unwrap(),
            RegionSpec::default()
        );
    }

    #[test]
    fn bad_regions_name_the_flag_and_the_value() {
        let d = Dims::new(100, 80, 60, true, true);
        let whole = Region::whole(d);
        for (text, want) in [
            ("1:2,3:4", "2 part(s)"),
            ("1-2,:,:", "no `:`"),
            ("a:2,:,:", "`a` is not a whole number"),
            ("-1:2,:,:", "`-1` is not a whole number"),
        ] {
            let e = RegionSpec::parse("--region", text).unwrap_err().to_string();
            assert!(e.contains("--region") && e.contains(want), "{text}: {e}");
        }
        let e = RegionSpec::parse("--bulk", "0:101,:,:")
            .unwrap()
            .resolve("--bulk", d, whole)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--bulk") && e.contains("x range 0:101 ends past the box (nx = 100"),
            "{e}"
        );
        let e = RegionSpec::parse("--bulk", ":,:,30:30")
            .unwrap()
            .resolve("--bulk", d, whole)
            .unwrap_err()
            .to_string();
        assert!(e.contains("z range 30:30 is empty"), "{e}");
    }
}
