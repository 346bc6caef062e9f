//! Mesh collision geometry of a URDF link: the file a `<mesh filename=...>`
//! names, found the way ROS tools find it, and read by mesh-loader (STL, OBJ,
//! COLLADA). The collision tests use the mesh's convex hull, as pybullet does
//! for moving links.

use std::path::{Path, PathBuf};

use nalgebra::Point3;

use crate::error::Error;

/// The file a URDF mesh name points to: `package://NAME/rest` is `rest`
/// under a folder `NAME` inside one of `package_dirs` (or `package_dirs`
/// entries named `NAME` themselves); `file://` and plain names are absolute
/// or relative to `base_dir`, the URDF's folder.
pub(crate) fn resolve(
    filename: &str,
    base_dir: Option<&Path>,
    package_dirs: &[PathBuf],
) -> Result<PathBuf, Error> {
    let relative_to_base = |rest: &str| match base_dir {
        Some(dir) if !Path::new(rest).is_absolute() => dir.join(rest),
        _ => PathBuf::from(rest),
    };
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
        let mut tried = Vec::new();
        for dir in package_dirs
            .iter()
            .chain(base_dir.map(Path::to_path_buf).iter())
        {
            for root in [dir.join(package), dir.clone()] {
                let candidate = if root.ends_with(package) {
                    root.join(inside)
                } else {
                    continue;
                };
                if candidate.is_file() {
                    return Ok(candidate);
                }
                tried.push(candidate);
            }
        }
        return Err(Error::Urdf(format!(
            "mesh {filename:?}: package {package:?} not found (looked for {}); pass the folder that holds it in package_dirs",
            if tried.is_empty() {
                "nothing: no package_dirs given".to_string()
            } else {
                tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
            }
        )));
    }
    let path = relative_to_base(filename.strip_prefix("file://").unwrap_or(filename));
    if path.is_file() {
        Ok(path)
    } else {
        Err(Error::Urdf(format!(
            "mesh file {} (from {filename:?}) does not exist",
            path.display()
        )))
    }
}

/// The vertices of the mesh file at `path`, scaled by `scale`, in the mesh's
/// frame. An unreadable, unknown or empty file is an error naming it.
pub(crate) fn vertices(path: &Path, scale: [f64; 3]) -> Result<Vec<Point3<f64>>, Error> {
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load(path)
        .map_err(|e| Error::Urdf(format!("cannot read mesh {}: {e}", path.display())))?;
    let points: Vec<Point3<f64>> = scene
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter())
        .map(|v| {
            Point3::new(
                f64::from(v[0]) * scale[0],
                f64::from(v[1]) * scale[1],
                f64::from(v[2]) * scale[2],
            )
        })
        .collect();
    if points.len() < 4 {
        return Err(Error::Urdf(format!(
            "mesh {} has {} vertices; a collision hull needs at least 4",
            path.display(),
            points.len()
        )));
    }
    if let Some(p) = points.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(Error::Urdf(format!(
            "mesh {} has a non-finite vertex {p:?}",
            path.display()
        )));
    }
    Ok(points)
}
