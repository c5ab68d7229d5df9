//! A typed builder of scene files, so that a test says which keys its scene
//! has instead of editing another scene's text.
//!
//! ```ignore
//! let text = SceneBuilder::new(1)
//!     .rebound(0.2)
//!     .box_size(40, 40, 40)
//!     .species(Species::sphere(8).count(10))
//!     .toml();
//! ```
//!
//! Typed setters cover the usual keys (box, boundaries, species, rotation,
//! insertion, stop, container, base, vibration, sleeping, checkpoint); `set`
//! and `unset` reach any key by its dotted path (`"box.nx"`,
//! `"insertion.every"`), wrong values and unknown keys included, so that
//! the refused scenes of the tests are built the same way as the good ones.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use toml::Table;
pub use toml::Value;

/// A scene under construction; `toml()` writes it.
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    root: Table,
    species: Vec<Species>,
    /// `species = []` written explicitly even with no species.
    empty_species: bool,
}

/// One `[[species]]` entry under construction.
#[derive(Clone, Debug)]
pub struct Species(Table);

/// Sets `path` (dot-separated tables, then the key) in `table`, creating
/// the tables on the way.
fn set_path(table: &mut Table, path: &str, value: Value) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let key = parts.pop().expect("a key");
    let mut t = table;
    for p in parts {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()))
            .as_table_mut()
            .unwrap_or_else(|| panic!("{p} is not a table"));
    }
    t.insert(key.to_string(), value);
}

/// Removes `path` from `table`; panics if it is not there, so that a test
/// never removes a key it does not have.
fn unset_path(table: &mut Table, path: &str) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let key = parts.pop().expect("a key");
    let mut t = table;
    for p in parts {
        t = t
            .get_mut(p)
            .and_then(Value::as_table_mut)
            .unwrap_or_else(|| panic!("no table {p}"));
    }
    t.remove(key).unwrap_or_else(|| panic!("no key {path}"));
}

impl SceneBuilder {
    /// A scene with `seed = seed` and nothing else.
    pub fn new(seed: u64) -> Self {
        let mut root = Table::new();
        root.insert("seed".into(), Value::Integer(seed as i64));
        SceneBuilder {
            root,
            species: Vec::new(),
            empty_species: false,
        }
    }

    /// Any key by its dotted path, e.g. `set("box.nx", 0)`.
    pub fn set(mut self, path: &str, value: impl Into<Value>) -> Self {
        set_path(&mut self.root, path, value.into());
        self
    }

    /// Removes a key set before.
    pub fn unset(mut self, path: &str) -> Self {
        unset_path(&mut self.root, path);
        self
    }

    /// `rebound = r`.
    pub fn rebound(self, r: f64) -> Self {
        self.set("rebound", r)
    }

    /// `[box]` with `nx`, `ny`, `nz` (both sides periodic unless set).
    pub fn box_size(self, nx: u32, ny: u32, nz: u32) -> Self {
        self.set("box.nx", nx).set("box.ny", ny).set("box.nz", nz)
    }

    /// `box.x = kind` (`"wall"` or `"periodic"`).
    pub fn x(self, kind: &str) -> Self {
        self.set("box.x", kind)
    }

    /// `box.y = kind`.
    pub fn y(self, kind: &str) -> Self {
        self.set("box.y", kind)
    }

    /// Walls on both x and y.
    pub fn walled(self) -> Self {
        self.x("wall").y("wall")
    }

    /// `[insertion] key = value` (`per_event`, `every`, `attempts`, ...).
    pub fn insertion(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("insertion.{key}"), value)
    }

    /// `[stop] max_steps = n`.
    pub fn max_steps(self, n: u32) -> Self {
        self.stop("max_steps", n)
    }

    /// `[stop] key = value` (`max_steps`, `settle_window`, ...).
    pub fn stop(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("stop.{key}"), value)
    }

    /// A cylindrical `[container]` of `diameter`.
    pub fn cylinder(self, diameter: impl Into<Value>) -> Self {
        self.container("shape", "cylinder")
            .container("diameter", diameter)
    }

    /// `[container] key = value`.
    pub fn container(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("container.{key}"), value)
    }

    /// `[base] key = value` (`height_map`, `scale`, `from_run`, ...).
    pub fn base(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("base.{key}"), value)
    }

    /// `[vibration] key = value`.
    pub fn vibration(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("vibration.{key}"), value)
    }

    /// `[sleeping] key = value`.
    pub fn sleeping(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("sleeping.{key}"), value)
    }

    /// `[checkpoint] key = value`.
    pub fn checkpoint(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("checkpoint.{key}"), value)
    }

    /// One more `[[species]]`.
    pub fn species(mut self, s: Species) -> Self {
        self.species.push(s);
        self
    }

    /// Changes species `i` (0-based) in place.
    pub fn edit_species(mut self, i: usize, f: impl FnOnce(Species) -> Species) -> Self {
        let s = self.species.remove(i);
        self.species.insert(i, f(s));
        self
    }

    /// Writes `species = []` when there are no species.
    pub fn no_species(mut self) -> Self {
        self.species.clear();
        self.empty_species = true;
        self
    }

    /// The scene as TOML text.
    pub fn toml(&self) -> String {
        let mut root = self.root.clone();
        if !self.species.is_empty() || self.empty_species {
            let list = self
                .species
                .iter()
                .map(|s| Value::Table(s.0.clone()))
                .collect();
            root.insert("species".into(), Value::Array(list));
        }
        toml::to_string(&root).expect("a scene serialises")
    }

    /// Writes the scene to `dir/name` and returns its path.
    pub fn write(&self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, self.toml()).unwrap();
        path
    }
}

impl Species {
    /// A species of `shape` without its size keys.
    pub fn shape(shape: &str) -> Self {
        let mut t = Table::new();
        t.insert("shape".into(), shape.into());
        Species(t)
    }

    /// A sphere of `diameter`.
    pub fn sphere(diameter: impl Into<Value>) -> Self {
        Self::shape("sphere").set("diameter", diameter)
    }

    /// A cuboid of `size` voxels.
    pub fn cuboid(size: [impl Into<Value>; 3]) -> Self {
        Self::shape("cuboid").set("size", Vec::from(size))
    }

    /// A cylinder of `diameter` and `length`.
    pub fn cylinder(diameter: impl Into<Value>, length: impl Into<Value>) -> Self {
        Self::shape("cylinder")
            .set("diameter", diameter)
            .set("length", length)
    }

    /// `count = n`.
    pub fn count(self, n: impl Into<Value>) -> Self {
        self.set("count", n)
    }

    /// `name = name`.
    pub fn name(self, name: &str) -> Self {
        self.set("name", name)
    }

    /// Any key of the species by its dotted path (`"rotation.step"`).
    pub fn set(mut self, path: &str, value: impl Into<Value>) -> Self {
        set_path(&mut self.0, path, value.into());
        self
    }

    /// Removes a key set before.
    pub fn unset(mut self, path: &str) -> Self {
        unset_path(&mut self.0, path);
        self
    }

    /// `[species.rotation] key = value`.
    pub fn rotation(self, key: &str, value: impl Into<Value>) -> Self {
        self.set(&format!("rotation.{key}"), value)
    }

    /// Turning by `step` degrees within `max_deviation` of the start.
    pub fn turning(self, step: impl Into<Value>, max_deviation: [impl Into<Value>; 3]) -> Self {
        self.rotation("step", step)
            .rotation("max_deviation", Vec::from(max_deviation))
    }
}

#[test]
fn the_builder_writes_what_it_is_told() {
    let text = SceneBuilder::new(1)
        .rebound(0.2)
        .box_size(40, 40, 40)
        .x("wall")
        .max_steps(10)
        .species(Species::sphere(8).count(10))
        .species(Species::cuboid([1, 2, 3]).count(2).turning(15, [45, 45, 0]))
        .toml();
    let v: Table = text.parse().unwrap();
    assert_eq!(v["seed"].as_integer(), Some(1));
    assert_eq!(v["box"]["x"].as_str(), Some("wall"));
    assert_eq!(v["stop"]["max_steps"].as_integer(), Some(10));
    let species = v["species"].as_array().unwrap();
    assert_eq!(species.len(), 2);
    assert_eq!(species[0]["diameter"].as_integer(), Some(8));
    assert_eq!(species[1]["rotation"]["step"].as_integer(), Some(15));
    let none = SceneBuilder::new(1).no_species().toml();
    assert!(none.contains("species = []"), "{none}");
    let without = SceneBuilder::new(1)
        .species(Species::sphere(8).unset("diameter"))
        .toml();
    assert!(!without.contains("diameter"), "{without}");
}
