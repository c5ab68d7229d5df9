//! A scene as Python gives it: the path of a scene file, TOML text, or a
//! dict (sent here as JSON, turned into TOML text and read as a file
//! would be, so that every check and message is the file's).

use std::path::Path;
use voxpack::{Error, Result, Scene};

/// How the Python side passed the scene.
pub enum SceneArg<'a> {
    /// A scene file: paths in it are relative to its folder.
    Path(&'a Path),
    /// TOML text: paths in it are relative to the current folder.
    Toml(&'a str),
    /// A dict as JSON text.
    Json(&'a str),
}

/// The scene and its TOML text (for keys the library does not read yet,
/// such as `[box] voxel_size`).
pub fn load(arg: SceneArg<'_>) -> Result<(Scene, String)> {
    match arg {
        SceneArg::Path(path) => {
            let scene = Scene::load(path)?;
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            Ok((scene, text))
        }
        SceneArg::Toml(text) => Ok((Scene::parse(text)?, text.to_string())),
        SceneArg::Json(json) => {
            let syntax = |message: String| Error::SceneSyntax {
                path: "<scene dict>".into(),
                message,
            };
            let value: serde_json::Value =
                serde_json::from_str(json).map_err(|e| syntax(e.to_string()))?;
            let text = toml::to_string(&value).map_err(|e| syntax(e.to_string()))?;
            let scene = Scene::parse(&text).map_err(|e| match e {
                Error::SceneSyntax { message, .. } => syntax(message),
                other => other,
            })?;
            Ok((scene, text))
        }
    }
}

/// `[box] voxel_size` of a scene's text (the length of one voxel in the
/// scene's unit); 1 when it is absent.
pub fn voxel_size(text: &str) -> f64 {
    let table: toml::Table = match toml::from_str(text) {
        Ok(t) => t,
        Err(_) => return 1.0,
    };
    match table.get("box").and_then(|b| b.get("voxel_size")) {
        Some(toml::Value::Float(v)) => *v,
        Some(toml::Value::Integer(v)) => *v as f64,
        _ => 1.0,
    }
}
