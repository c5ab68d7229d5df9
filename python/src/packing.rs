//! `_Packing`: a packed (or checkpointed) box held in this process, and
//! the arrays made from it. Each array is made once per call, straight
//! into a `bytearray` that NumPy then views without a copy
//! (`numpy.frombuffer`): one byte (bool, species) or four (labels) per
//! voxel, after a check that the memory is there.

use crate::errors::OrRaise;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};
use std::path::PathBuf;
use voxpack::export::Data;
use voxpack::export::source::fill;
use voxpack::output::{ParticleRow, RunFacts, Summary, particle_rows};
use voxpack::run::RunFolder;
use voxpack::run::layout::SUMMARY_JSON;
use voxpack::stats::{self, Packing, Region, ZIndex};
use voxpack::{Dims, Engine, Error};

/// A packing held in memory (or mapped from its run folder, whose lock is
/// then held as long as this object lives).
#[pyclass(name = "_Packing", module = "voxpack._voxpack", frozen)]
pub struct RawPacking {
    engine: Engine,
    /// The run folder; `None` for a packing made in memory.
    dir: Option<PathBuf>,
    /// Held while the box is mapped from the folder's `box.bits`.
    _lock: Option<RunFolder>,
    /// The scene's TOML text.
    scene_text: String,
    /// What the summary says of the run besides the engine.
    facts: RunFacts,
}

impl RawPacking {
    /// A packing of `engine`; the lock of `folder` is kept only while the
    /// box is mapped from it.
    pub fn new(
        mut engine: Engine,
        dir: Option<PathBuf>,
        folder: Option<RunFolder>,
        scene_text: String,
        facts: RunFacts,
    ) -> RawPacking {
        let lock = folder.filter(|_| engine.grid().is_mapped());
        // A packing is not stepped again: its sweep's helper threads go
        // (one thread needs none, so this cannot fail).
        let _ = engine.set_threads(1);
        RawPacking {
            engine,
            dir,
            _lock: lock,
            scene_text,
            facts,
        }
    }
}

/// A `bytearray` of `len` bytes filled by `f` with the GIL released,
/// after the memory check of `what`.
fn filled<'py>(
    py: Python<'py>,
    what: &str,
    len: u64,
    f: impl FnOnce(&mut [u8]) + Send,
) -> PyResult<Bound<'py, PyByteArray>> {
    voxpack::memory::check(what, len).or_raise()?;
    let len = usize::try_from(len)
        .map_err(|_| Error::Memory {
            what: what.into(),
            bytes: len,
            avail: usize::MAX as u64,
        })
        .or_raise()?;
    PyByteArray::new_with(py, len, |buf| {
        py.detach(|| f(buf));
        Ok(())
    })
}

/// Occupancy of the box words, one byte per voxel (x fastest, then y,
/// then z): 1 for solid, or for void when `pores`.
fn unpack(d: Dims, words: &[u64], pores: bool, out: &mut [u8]) {
    let flip = u64::from(pores);
    let rows = words.chunks_exact(d.layer_words() / d.ny as usize);
    for (row, dst) in rows.zip(out.chunks_exact_mut(d.nx as usize)) {
        for (&word, chunk) in row.iter().zip(dst.chunks_mut(64)) {
            for (b, v) in chunk.iter_mut().enumerate() {
                *v = ((word >> b & 1) ^ flip) as u8;
            }
        }
    }
}

/// A label view of the whole box (`Data::Labels` or `Data::Species`), as
/// `voxpack export` writes it.
fn draw_labels<T: voxpack::export::source::Value>(engine: &Engine, data: Data, out: &mut [T]) {
    let packing = Packing::of_engine(engine);
    let index = ZIndex::new(&packing);
    let whole = Region::whole(packing.dims());
    fill(&packing, Some(&index), data, &whole, out);
}

impl RawPacking {
    /// How the run ended: its kind and in words.
    pub fn stop_of(&self) -> Option<(&'static str, String)> {
        self.engine.stop_reason().map(|s| (s.kind(), s.to_string()))
    }

    /// (particles in, particles of the scene).
    pub fn counts_of(&self) -> (u64, u64) {
        (
            self.engine.particles().len() as u64,
            self.engine.setup().total_particles(),
        )
    }
}

#[pymethods]
impl RawPacking {
    /// (nx, ny, nz).
    fn dims(&self) -> (u32, u32, u32) {
        let d = self.engine.grid().dims();
        (d.nx, d.ny, d.nz)
    }

    /// The run folder, or None.
    fn folder(&self) -> Option<PathBuf> {
        self.dir.clone()
    }

    /// Time steps done.
    fn step(&self) -> u64 {
        self.engine.step()
    }

    /// How the run ended (`settled`, `max_steps`, `box_full`) and in
    /// words; None while it goes on (a checkpoint).
    fn stop(&self) -> Option<(&'static str, String)> {
        self.stop_of()
    }

    /// (particles in, particles of the scene).
    fn counts(&self) -> (u64, u64) {
        self.counts_of()
    }

    /// Whether the box is memory-mapped from the run folder.
    fn mapped(&self) -> bool {
        self.engine.grid().is_mapped()
    }

    fn scene_toml(&self) -> &str {
        &self.scene_text
    }

    fn voxel_size(&self) -> f64 {
        crate::scene_arg::voxel_size(&self.scene_text)
    }

    /// One byte per voxel, (z, y, x) order: 1 solid (particles and fixed
    /// voxels), or 1 void with `pores`.
    fn occupancy<'py>(&self, py: Python<'py>, pores: bool) -> PyResult<Bound<'py, PyByteArray>> {
        let d = self.engine.grid().dims();
        let words = self.engine.grid().words();
        let what = if pores {
            "the pores array"
        } else {
            "the solid array"
        };
        filled(py, what, d.voxels(), |out| unpack(d, words, pores, out))
    }

    /// Four bytes (native u32) per voxel: particle id + 1, 0 void,
    /// 2^32 - 1 a fixed voxel.
    fn labels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        let d = self.engine.grid().dims();
        let engine = &self.engine;
        let bytes = d.voxels().saturating_mul(4);
        filled(py, "the labels array", bytes, |out| {
            match bytemuck::try_cast_slice_mut::<u8, u32>(out) {
                Ok(labels) => draw_labels(engine, Data::Labels, labels),
                // Python's allocator aligns a buffer this large; should it
                // not, the labels are drawn aside and copied.
                Err(_) => {
                    let mut labels = vec![0u32; out.len() / 4];
                    draw_labels(engine, Data::Labels, &mut labels);
                    out.copy_from_slice(bytemuck::cast_slice(&labels));
                }
            }
        })
    }

    /// One byte per voxel: scene species index + 1, 0 void, 255 fixed.
    fn species<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        let d = self.engine.grid().dims();
        let engine = &self.engine;
        filled(py, "the species array", d.voxels(), |out| {
            draw_labels(engine, Data::Species, out)
        })
    }

    /// The particle table by id as columns of bytes (native order):
    /// `id` u32, `species` u16, `anchor` i32 x 3, `centroid` f64 x 3,
    /// `quaternion` f64 x 4 (w, x, y, z), `voxels` u64; and `names`, the
    /// name of each species index.
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = particle_rows(&self.engine);
        let out = PyDict::new(py);
        // One column: N values of type T per particle, as native bytes.
        fn column<T: bytemuck::Pod, const N: usize>(
            rows: &[ParticleRow<'_>],
            f: impl Fn(&ParticleRow<'_>) -> [T; N],
        ) -> Vec<T> {
            rows.iter().flat_map(f).collect()
        }
        let put = |name: &str, bytes: &[u8]| out.set_item(name, PyByteArray::new(py, bytes));
        put("id", bytemuck::cast_slice(&column(&rows, |r| [r.id])))?;
        put(
            "species",
            bytemuck::cast_slice(&column(&rows, |r| [r.species])),
        )?;
        put(
            "anchor",
            bytemuck::cast_slice(&column(&rows, |r| [r.x, r.y, r.z])),
        )?;
        put(
            "centroid",
            bytemuck::cast_slice(&column(&rows, |r| [r.cx, r.cy, r.cz])),
        )?;
        let quaternion = column(&rows, |r| [r.qw, r.qx, r.qy, r.qz]);
        put("quaternion", bytemuck::cast_slice(&quaternion))?;
        put(
            "voxels",
            bytemuck::cast_slice(&column(&rows, |r| [r.voxels])),
        )?;
        let names: Vec<&str> = self
            .engine
            .setup()
            .classes()
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        out.set_item("names", names)?;
        Ok(out)
    }

    /// The summary as JSON text: the folder's `summary.json` when the run
    /// finished and wrote it; otherwise measured now, as `voxpack stats`
    /// would (a pass over the box and the particles).
    fn summary_json(&self, py: Python<'_>) -> PyResult<String> {
        if let Some(dir) = &self.dir
            && self.engine.stop_reason().is_some()
        {
            let path = dir.join(SUMMARY_JSON);
            if path.is_file() {
                return std::fs::read_to_string(&path)
                    .map_err(|e| Error::io(&path, e))
                    .or_raise();
            }
        }
        let engine = &self.engine;
        let facts = &self.facts;
        py.detach(|| {
            let packing = Packing::of_engine(engine);
            let m = stats::measure(&packing, &stats::Options::for_engine(engine))?;
            let facts = RunFacts {
                stop: engine.stop_reason(),
                ..facts.clone()
            };
            serde_json::to_string_pretty(&Summary::new(engine, &facts, &m))
                .map_err(|e| Error::value("summary", e.to_string()))
        })
        .or_raise()
    }
}
